//! Schema runtime of Dynamic Schema Hierarchies: schemas, levels, arbitration, clocks, trace.
