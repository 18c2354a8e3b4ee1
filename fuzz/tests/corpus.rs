//! Every seed and every input that once made a target fail, through the targets without AFL:
//! `cargo test --manifest-path fuzz/Cargo.toml`. A crash found by `fuzz/run.sh` is kept in
//! `fuzz/regressions/<target>/` once fixed (with a named test in the crate it was in).
use std::fs;
use std::path::Path;

fn inputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let Ok(entries) = fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut files: Vec<_> = entries
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.is_file())
        .map(|p| (p.display().to_string(), fs::read(&p).expect("input file")))
        .collect();
    files.sort();
    files
}

#[test]
fn every_seed_passes_every_target_check() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (target, run) in dsh_fuzz::TARGETS {
        let seeds = inputs(&root.join("corpus").join(target));
        assert!(seeds.len() >= 4, "{target}: {} seeds", seeds.len());
        for (name, bytes) in seeds {
            eprintln!("{name}");
            run(&bytes);
        }
    }
}

#[test]
fn every_input_that_once_failed_passes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (target, run) in dsh_fuzz::TARGETS {
        for (name, bytes) in inputs(&root.join("regressions").join(target)) {
            eprintln!("{name}");
            run(&bytes);
        }
    }
}

#[test]
fn seeds_on_disk_are_the_generated_ones() {
    // `cargo run --bin seeds` writes the corpus; a stale copy would fuzz from other traffic.
    let out = std::env::temp_dir().join(format!("dsh-fuzz-seeds-{}", std::process::id()));
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_seeds"))
        .arg(&out)
        .status()
        .expect("seeds runs");
    assert!(status.success());
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus");
    for (target, _) in dsh_fuzz::TARGETS {
        let generated = inputs(&out.join(target));
        let committed = inputs(&root.join(target));
        let names = |v: &[(String, Vec<u8>)]| {
            v.iter()
                .map(|(n, b)| (Path::new(n).file_name().map(|f| f.to_owned()), b.clone()))
                .collect::<Vec<_>>()
        };
        assert_eq!(
            names(&generated),
            names(&committed),
            "{target}: regenerate the seeds"
        );
    }
    let _ = fs::remove_dir_all(&out);
}
