//! AFL++ entry point of [`dsh_fuzz::p2os_packet`]; built by `cargo afl build --features afl`
//! (`fuzz/run.sh`). Run alone it reads one input from stdin, to replay a crash.
fn main() {
    afl::fuzz!(|data: &[u8]| dsh_fuzz::p2os_packet(data));
}
