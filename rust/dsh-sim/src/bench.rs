//! Benchmarks (not tests): sonar rays per second beside a brute-force loop, robot-steps per
//! second as a real-time factor, and camera frames per second; callable from Python.
