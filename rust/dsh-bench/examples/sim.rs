//! Prints the simulator benchmark: `cargo run --release -p dsh-bench --example sim [MAP]`.

fn main() {
    let options = dsh_bench::sim::BenchOptions {
        map: std::env::args().nth(1).map(std::path::PathBuf::from),
        ..Default::default()
    };
    match dsh_bench::sim::run(&options) {
        Ok(report) => print!("{report}"),
        Err(e) => {
            eprintln!("bench: {e}");
            std::process::exit(1);
        }
    }
}
