//! Compiles the variadic FMI logger callback (`src/logger.c`), which stable Rust
//! cannot define itself.

fn main() {
    println!("cargo::rerun-if-changed=src/logger.c");
    cc::Build::new().file("src/logger.c").warnings(true).compile("cosim_logger");
}
