"""The output names before the renames (units in every name, one lowercase ``_n`` for newtons), and
reading by an old name for one release: ``result["miner_x"]`` still gives ``result["miner_x_m"]``, with a
``DeprecationWarning``. docs/changelog.md lists the same renames."""

from __future__ import annotations

import warnings
from typing import Any

RENAMED: dict[str, str] = {
    "t": "t_s",
    "miner_x": "miner_x_m",
    "miner_y": "miner_y_m",
    "miner_z": "miner_z_m",
    "miner_u": "miner_u_m_s",
    "miner_v": "miner_v_m_s",
    "miner_w": "miner_w_m_s",
    "miner_sinkage": "miner_sinkage_m",
    "track_speed_left": "track_speed_left_m_s",
    "track_speed_right": "track_speed_right_m_s",
    "track_command_left": "track_command_left_m_s",
    "track_command_right": "track_command_right_m_s",
    "thrust_left": "thrust_left_n",
    "thrust_right": "thrust_right_n",
    "resistance_total": "resistance_total_n",
    "load_left": "load_left_n",
    "load_right": "load_right_n",
    "drag_long": "drag_long_n",
    "ship_x": "ship_x_m",
    "ship_y": "ship_y_m",
    "ship_z": "ship_z_m",
    "ship_vx": "ship_vx_m_s",
    "ship_vy": "ship_vy_m_s",
    "ship_command_vx": "ship_command_vx_m_s",
    "ship_command_vy": "ship_command_vy_m_s",
    "buffer_x": "buffer_x_m",
    "buffer_y": "buffer_y_m",
    "buffer_z": "buffer_z_m",
    "lift_top_tension": "lift_top_tension_n",
    "hose_top_tension": "hose_top_tension_n",
    "hose_force_long": "hose_force_long_n",
    "hose_force_lat": "hose_force_lat_n",
    "hose_force_vert": "hose_force_vert_n",
    "path_s": "path_s_m",
    "hose_max_tension": "hose_max_tension_n",
    "hose_force_long_min_N": "hose_force_long_min_n",
    "hose_force_long_max_N": "hose_force_long_max_n",
    "hose_force_lat_absmax_N": "hose_force_lat_absmax_n",
    "hose_force_vert_mean_N": "hose_force_vert_mean_n",
    "hose_force_vert_min_N": "hose_force_vert_min_n",
    "hose_force_vert_max_N": "hose_force_vert_max_n",
    "hose_max_tension_N": "hose_max_tension_n",
}


class RenamedKeys(dict):
    """A dict that answers an old name with its new name's value (and a DeprecationWarning)."""

    def __missing__(self, key: Any) -> Any:
        new = RENAMED.get(key) if isinstance(key, str) else None
        if new is None or not dict.__contains__(self, new):
            raise KeyError(key)
        warnings.warn(f"{key!r} is now {new!r} (units in the name); the old name goes in the next release",
                      DeprecationWarning, stacklevel=2)
        return self[new]


def renamed(table: dict[str, Any]) -> dict[str, Any]:
    """``table`` (a summary or columns read from a file written before the renames) with the new names."""
    return {RENAMED.get(k, k): v for k, v in table.items()}
