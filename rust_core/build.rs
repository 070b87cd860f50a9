//! Embeds the repository's `configs/` (systems, paths, env and training configs, scenarios) in the crate,
//! so an installed wheel carries its defaults (io::packaged writes them out on first use). The folder
//! stays the one source: every file under it is listed here at build time, and cargo rebuilds when one
//! changes or is added.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut entries: Vec<PathBuf> =
        std::fs::read_dir(dir).expect("configs/ is readable").map(|e| e.expect("a readable entry").path()).collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            walk(&path, out);
        } else if path.extension().is_some_and(|e| e == "toml") {
            println!("cargo:rerun-if-changed={}", path.display());
            out.push(path);
        }
    }
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("configs");
    let root = root.canonicalize().expect("the repository's configs/ folder beside rust_core/");
    let mut files = Vec::new();
    walk(&root, &mut files);
    let mut table = String::from("/// Every file of the repository's configs/ at build time: (path relative to it, contents).\npub static FILES: &[(&str, &str)] = &[\n");
    for f in &files {
        let relative = f.strip_prefix(&root).expect("under configs/").to_string_lossy().replace('\\', "/");
        writeln!(table, "    ({relative:?}, include_str!({:?})),", f.display().to_string()).unwrap();
    }
    table.push_str("];\n");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("packaged_configs.rs");
    std::fs::write(out, table).expect("OUT_DIR is writable");
}
