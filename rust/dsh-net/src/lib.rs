//! JDE otos/oculo networking over std sockets and threads.
//!
//! [`server`] is the plumbing both servers share: the listener, the 20-byte name handshake, line
//! reading through dsh-proto's codecs, a bounded outbox with its own writer thread per client
//! (a client that never reads loses messages, counted, and is dropped once it has not taken a
//! byte for a while), and the counters.
//! [`client`] holds the clients of both protocols: a background thread per connection keeps the
//! latest readings and reconnects when the link breaks; callers wait on condition variables,
//! never poll.
//! [`keepalive`] has the kernel probe a silent peer; [`fault`] is a fault-injecting TCP proxy
//! for the tests and `dsh bench link`.
pub mod client;
pub mod fault;
pub mod keepalive;
pub mod server;
