//! The C API, exercised by a C program compiled with the system's C compiler and run, against the Rust
//! core on the same module image and exchanges.

use std::path::PathBuf;
use std::process::Command;

use dyndiag_embed::{Core, Image};
use dyndiag_rng::SplitMix64;

mod common;

/// The static library, brought up to date for this test's profile: `cargo test` builds only what the
/// tests link, the `rlib`, so a `.a` left by an earlier build may predate the source. Cargo makes this
/// a no-op when it is fresh.
fn static_lib() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let profile_dir = exe.parent().and_then(|p| p.parent()).unwrap().to_path_buf();
    let lib = profile_dir.join("libdyndiag_embed_c.a");
    let target = profile_dir.parent().unwrap();
    let mut cmd = Command::new(env!("CARGO"));
    cmd.args(["build", "-p", "dyndiag-embed-c", "--lib"])
        .env("CARGO_TARGET_DIR", target);
    if profile_dir.file_name().is_some_and(|n| n == "release") {
        cmd.arg("--release");
    }
    let status = cmd.status().expect("cargo runs");
    assert!(status.success(), "building the static library");
    lib
}

#[test]
fn c_program_agrees_with_the_rust_core() {
    let lib = static_lib();
    assert!(lib.exists(), "static library not built at {}", lib.display());
    let image_words = &common::kf_image();
    let dir = std::env::temp_dir().join(format!("dyndiag-c-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let image_file = dir.join("kf.img");
    std::fs::write(
        &image_file,
        image_words
            .iter()
            .flat_map(|w| w.to_le_bytes())
            .collect::<Vec<u8>>(),
    )
    .unwrap();

    // A random script of receives and sends, and what the Rust core answers.
    let image = Image::parse(image_words).unwrap();
    let mut state = vec![0; image.state_words()];
    let mut core = Core::new(image, &mut state).unwrap();
    let mut rng = SplitMix64(11);
    let mut script = String::new();
    let mut expected = format!("ins {} outs {}\n", image.ins(), image.outs());
    for _ in 0..400 {
        if rng.chance(0.5) {
            let e = rng.below(image.ins());
            let n = image.in_slots(e).unwrap().len();
            let words: Vec<u64> = (0..n).map(|_| rng.next_u64() & 3).collect();
            let resets: Vec<bool> = (0..n).map(|_| rng.chance(0.1)).collect();
            script += &format!("r {e} {n}");
            for (w, r) in words.iter().zip(&resets) {
                script += &format!(" {w} {}", u8::from(*r));
            }
            script += "\n";
            core.receive(e, &words, &resets).unwrap();
        } else {
            let e = rng.below(image.outs());
            let n = image.out_slots(e).unwrap().len();
            script += &format!("s {e} {n}\n");
            let mut words = vec![0; n];
            let mut resets = vec![false; n];
            core.send(e, &mut words, &mut resets).unwrap();
            expected += &format!("send {e}");
            for (w, r) in words.iter().zip(&resets) {
                expected += &format!(" {w}:{}", u8::from(*r));
            }
            expected += "\n";
        }
    }
    let script_file = dir.join("script.txt");
    std::fs::write(&script_file, script).unwrap();

    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let prog = dir.join("roundtrip");
    let cc = Command::new("gcc")
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-O2", "-I"])
        .arg(manifest.join("include"))
        .arg(manifest.join("tests/c/roundtrip.c"))
        .arg("-o")
        .arg(&prog)
        .arg(&lib)
        .args(["-lpthread", "-ldl", "-lm"])
        .output()
        .expect("gcc runs");
    assert!(
        cc.status.success(),
        "gcc: {}",
        String::from_utf8_lossy(&cc.stderr)
    );
    let run = Command::new(&prog)
        .arg(&image_file)
        .arg(&script_file)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "exit {:?}: {}",
        run.status.code(),
        String::from_utf8_lossy(&run.stderr)
    );
    assert_eq!(String::from_utf8_lossy(&run.stdout), expected);
    let _ = std::fs::remove_dir_all(&dir);
}
