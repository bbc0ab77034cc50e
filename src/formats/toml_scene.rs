//! octoray's native scene format (TOML); every key is documented in docs/scene-format.md.

use crate::{Error, Result, scene::Scene};
use std::path::Path;

pub fn load(path: &Path) -> Result<Scene> {
    Err(Error::file(path, "TOML scenes: not implemented yet"))
}
