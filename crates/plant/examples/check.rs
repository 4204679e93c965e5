//! Check plant files: `cargo run -p dyndiag-plant --example check -- FILE...`
//!
//! Prints every problem of each file (`file:line:col: error: key: message`), or a summary of the plant
//! and its nominal matrices; exits with status 1 when a file has problems.

use dyndiag_plant::Plant;

fn main() {
    let mut failed = false;
    for path in std::env::args().skip(1) {
        match Plant::load(&path) {
            Ok(p) => {
                let channels = if p.is_siso() {
                    String::new()
                } else {
                    format!(
                        ", inputs {}, outputs {}",
                        p.input_names.join(", "),
                        p.output_names.join(", ")
                    )
                };
                println!(
                    "{path}: ok: \"{}\", n = {}, m = {}{channels}, {} parameters, {} fault hypotheses, {} banks",
                    p.name,
                    p.n(),
                    p.m(),
                    p.parameters().len(),
                    p.faults.len(),
                    p.banks.len()
                );
                match p.matrices(p.parameters()) {
                    // one input: G printed as a row, as the file writes it
                    Ok(lti) if lti.p() == 1 => {
                        println!("F ={}G ={}H ={}E ={}", lti.f, lti.g.transpose(), lti.h, lti.e)
                    }
                    Ok(lti) => println!("F ={}G ={}H ={}E ={}D ={}", lti.f, lti.g, lti.h, lti.e, lti.d),
                    Err(e) => println!("{e}"),
                }
            }
            Err(d) => {
                eprintln!("{d}");
                failed = true;
            }
        }
    }
    std::process::exit(i32::from(failed));
}
