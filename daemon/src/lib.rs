//! akrod library: services and links (tested without sockets), used by the `akrod` binary.
