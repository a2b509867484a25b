// torch-sys exports the directory holding libtorch (the PyPI wheel's torch/lib) as
// DEP_TCH_LIBTORCH_LIB; bake it into the rpath of everything this package links, so
// `cargo test`/`cargo run` find libtorch without LD_LIBRARY_PATH.
fn main() {
    println!("cargo:rerun-if-env-changed=DEP_TCH_LIBTORCH_LIB");
    if let Ok(dir) = std::env::var("DEP_TCH_LIBTORCH_LIB") {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
