//! Fuzz targets (tests/): see the crate description.
