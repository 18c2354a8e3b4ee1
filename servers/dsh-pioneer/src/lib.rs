//! The simulator's Pioneer port: serves each simulated robot over TCP with the P2OS protocol.
