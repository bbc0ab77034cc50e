//! Eric Haines' Neutral File Format, as used by the Standard Procedural Databases.

use crate::{Error, Result, scene::Scene};
use std::path::Path;

pub fn load(path: &Path) -> Result<Scene> {
    Err(Error::file(path, "NFF scenes: not implemented yet"))
}
