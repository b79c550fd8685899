//! Grid processing: hole filling, smoothing, decimation and resampling.
