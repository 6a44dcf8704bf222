//! Build script. With the `python` feature it passes on pyo3's cfgs for the Python being
//! built for; `src/python/operator.rs` reads `Py_GIL_DISABLED` (a free-threaded build).

fn main() {
    #[cfg(feature = "python")]
    pyo3_build_config::use_pyo3_cfgs();
}
