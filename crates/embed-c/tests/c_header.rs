//! `include/dyndiag.h` compiles cleanly (`-Wall -Wextra -Wpedantic -Werror`) for 32-bit and 64-bit
//! x86 targets, as C99, C11, C17 and C++11, and its prototypes have the types of the Rust functions on
//! each (`tests/c/header_types.c`). The 32-bit check is syntax and types only and freestanding: it
//! needs a gcc that accepts `-m32`, not a 32-bit C library. Where gcc cannot target 32 bits the test
//! fails and says so; it never passes without having compiled for both.

use std::path::PathBuf;
use std::process::{Command, Output};

fn run(cmd: &mut Command) -> Output {
    let shown = format!("{cmd:?}");
    cmd.output().unwrap_or_else(|e| panic!("cannot run {shown}: {e}"))
}

/// Fails with an explanation unless `cc` can compile freestanding code for the pointer width of
/// `bits`.
fn require_target(cc: &str, lang: &str, bits: u32) {
    let mut cmd = Command::new(cc);
    cmd.arg(format!("-m{bits}"))
        .args(["-ffreestanding", "-fsyntax-only", "-x", lang, "-"])
        .stdin(std::fs::File::open(probe_source()).expect("probe source"));
    let out = run(&mut cmd);
    assert!(
        out.status.success(),
        "{cc} cannot compile for -m{bits} here, so dyndiag.h cannot be checked for {bits}-bit targets \
         (a gcc for x86 accepts -m32 and -m64 with -ffreestanding, without a 32-bit C library): {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A translation unit that includes only the freestanding headers dyndiag.h relies on.
fn probe_source() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/c/probe.c")
}

fn check(cc: &str, lang: &str, std: &str, bits: u32) {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut cmd = Command::new(cc);
    cmd.arg(format!("-m{bits}"))
        .arg(format!("-std={std}"))
        .args(["-x", lang, "-ffreestanding", "-fsyntax-only"])
        .args(["-Wall", "-Wextra", "-Wpedantic", "-Werror"])
        .arg(format!("-DDD_POINTER_BYTES={}", bits / 8))
        .arg("-I")
        .arg(manifest.join("include"))
        .arg(manifest.join("tests/c/header_types.c"));
    let out = run(&mut cmd);
    assert!(
        out.status.success(),
        "dyndiag.h does not compile cleanly as {std} for {bits}-bit targets ({cmd:?}):\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn header_compiles_as_c_for_32_and_64_bit_targets() {
    for bits in [32, 64] {
        require_target("gcc", "c", bits);
        for std in ["c99", "c11", "c17"] {
            check("gcc", "c", std, bits);
        }
    }
}

#[test]
fn header_compiles_as_cpp_for_32_and_64_bit_targets() {
    for bits in [32, 64] {
        require_target("g++", "c++", bits);
        check("g++", "c++", "c++11", bits);
    }
}
