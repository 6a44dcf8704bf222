//! Build script. With the `python` feature it passes on pyo3's cfgs for the Python being
//! built for; `src/python/operator.rs` reads `Py_GIL_DISABLED` (a free-threaded build).

fn main() {
    // Without a rerun directive cargo reruns the script, and so rebuilds the library, when
    // any file of the package changes (a test, a bench, a doc page).
    println!("cargo:rerun-if-changed=build.rs");
    #[cfg(feature = "python")]
    pyo3_build_config::use_pyo3_cfgs();
}
