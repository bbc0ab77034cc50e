//! Scene files: NFF and TOML load into exactly the expected model, and every bad input gets an
//! error naming the file, the line and what was expected.

mod nff;
mod toml_errors;
mod toml_scene;
