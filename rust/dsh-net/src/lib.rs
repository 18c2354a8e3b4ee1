//! JDE otos/oculo networking over std sockets and threads.
//!
//! [`server`] is the plumbing both servers share: the listener, the 20-byte name handshake, line
//! reading through dsh-proto's codecs, a bounded outbox with its own writer thread per client
//! (a client that never reads loses messages, counted, and stalls nobody), and the counters.
//! [`client`] holds the clients of both protocols: a background reader thread per connection
//! keeps the latest readings; callers wait on condition variables, never poll.
pub mod client;
pub mod server;
