//! Wire codecs without I/O: Pioneer P2OS packets and the JDE otos/oculo line protocol.
