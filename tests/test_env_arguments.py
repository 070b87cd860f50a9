"""One declaration per env argument: the core's ENV_ARGUMENTS (deepsea_core::io::env) names every keyword
argument of the env and the vector envs with its type, default and meaning; the Python fronts' signatures,
the bindings' constructor and the stub must agree with it, and the docstrings and the docs' table are made
from it."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import pytest

from deepsea_gym import _core
from deepsea_gym.env import ENV_ARGUMENTS, DeepSeaMiningEnv
from deepsea_gym.vector import DeepSeaMiningVecEnv, DeepSeaMiningVectorEnv

ROOT = Path(__file__).resolve().parents[1]
FRONTS = {"env": DeepSeaMiningEnv, "vec_env": DeepSeaMiningVecEnv, "vector_env": DeepSeaMiningVectorEnv}
BY_NAME = {a["name"]: a for a in ENV_ARGUMENTS}


def _params(cls) -> list[inspect.Parameter]:
    return [p for p in inspect.signature(cls.__init__).parameters.values()
            if p.name != "self" and p.kind is not inspect.Parameter.VAR_KEYWORD]


def test_every_argument_is_declared_once_with_a_meaning():
    assert len(BY_NAME) == len(ENV_ARGUMENTS)
    for a in ENV_ARGUMENTS:
        assert a["meaning"].strip() and a["python_type"].strip(), a
        assert a["fronts"] and set(a["fronts"]) <= set(FRONTS), a


def test_the_single_env_takes_exactly_its_arguments_in_the_declared_order_with_their_defaults_and_types():
    declared = [a for a in ENV_ARGUMENTS if "env" in a["fronts"]]
    params = _params(DeepSeaMiningEnv)
    assert [p.name for p in params] == [a["name"] for a in declared]
    for p, a in zip(params, declared):
        assert p.default == a["default"], (p.name, p.default, a["default"])
        assert p.annotation == a["python_type"], (p.name, p.annotation, a["python_type"])


@pytest.mark.parametrize("front", ["vec_env", "vector_env"])
def test_a_vector_env_names_its_own_arguments_as_declared_and_passes_the_env_arguments_on(front):
    cls = FRONTS[front]
    own = {a["name"] for a in ENV_ARGUMENTS if front in a["fronts"]}
    for p in _params(cls):
        assert p.name in own, f"{cls.__name__}({p.name}=...) is not declared for {front}"
        a = BY_NAME[p.name]
        assert p.default == a["default"], (p.name, p.default, a["default"])
        assert p.annotation == a["python_type"], (p.name, p.annotation, a["python_type"])
    # What it does not name explicitly it takes through **env_kwargs, which go to the core as the
    # single env's do: so they must be the single env's arguments.
    assert any(p.kind is inspect.Parameter.VAR_KEYWORD for p in inspect.signature(cls.__init__).parameters.values())
    passed_on = own - {p.name for p in _params(cls)}
    assert all("env" in BY_NAME[n]["fronts"] for n in passed_on), passed_on


def test_the_bindings_constructor_takes_the_core_arguments_each_defaulting_to_none():
    params = inspect.signature(_core.VecEnvCore).parameters.values()
    assert {p.name for p in params} == {a["name"] for a in ENV_ARGUMENTS if a["core"]}
    assert all(p.kind is inspect.Parameter.KEYWORD_ONLY and p.default is None for p in params)


def test_the_stub_declares_the_bindings_constructor_as_it_is():
    tree = ast.parse((ROOT / "py_env/python/deepsea_gym/_core.pyi").read_text())
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "VecEnvCore")
    init = next(n for n in cls.body if isinstance(n, ast.FunctionDef) and n.name == "__init__")
    names = [a.arg for a in init.args.kwonlyargs]
    assert names == [p.name for p in inspect.signature(_core.VecEnvCore).parameters.values()]
    assert all(isinstance(d, ast.Constant) and d.value is None for d in init.args.kw_defaults)


def test_every_docstring_lists_its_fronts_arguments_from_the_declaration():
    for front, cls in FRONTS.items():
        for a in ENV_ARGUMENTS:
            if front in a["fronts"]:
                assert f"``{a['name']}`` (``{a['python_type']}``" in cls.__doc__, (front, a["name"])
                assert a["meaning"] in cls.__doc__


def test_an_argument_left_out_takes_the_declared_default_in_the_core():
    env = DeepSeaMiningEnv()
    core = _core.VecEnvCore(config_dir=str(ROOT / "configs"))
    assert core.num_envs == BY_NAME["num_envs"]["default"]
    assert core.observation_len == env.observation_space.shape[0]
    assert core.env_config() == env._core.env_config()


def test_gym_make_refuses_unknown_keywords_at_once_naming_the_closest():
    import gymnasium as gym

    from deepsea_gym import ConfigError

    with pytest.raises(ConfigError) as e:
        gym.make("deepsea_gym/DeepSeaPathFollowingYawRate-v0", rewrd={"progress": 1.0}, colour=1)
    assert "'rewrd' is not an argument (did you mean 'reward'?)" in str(e.value)
    assert "'colour' is not an argument" in str(e.value)
    with pytest.raises(ConfigError, match=r"'thread' is not an argument \(did you mean 'threads'\?\)"):
        gym.make_vec("deepsea_gym/DeepSeaPathFollowingYawRate-v0", num_envs=2,
                     vectorization_mode="vector_entry_point", thread=2)


def test_a_type_error_in_a_table_argument_blames_the_arguments_with_the_value():
    from deepsea_gym import ConfigError

    with pytest.raises(ConfigError) as e:
        DeepSeaMiningEnv(reward={"progress": "high"})
    [problem] = e.value.problems
    assert problem["source"] == "<env kwargs>" and problem["key"] == "reward.progress"
    assert problem["value"] == '"high"'
