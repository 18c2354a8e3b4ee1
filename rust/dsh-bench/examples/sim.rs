//! Prints the simulator benchmark: `cargo run --release -p dsh-sim --example bench [MAP]`.

fn main() {
    let options = dsh_sim::bench::BenchOptions {
        map: std::env::args().nth(1).map(std::path::PathBuf::from),
        ..Default::default()
    };
    match dsh_sim::bench::run(&options) {
        Ok(report) => print!("{report}"),
        Err(e) => {
            eprintln!("bench: {e}");
            std::process::exit(1);
        }
    }
}
