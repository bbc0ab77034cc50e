//! Where outputs go, checked before the work that makes them.
//!
//! * An output never replaces one of the run's inputs (the scene file, its meshes, MTL files
//!   and textures; the images `diff` compares): same file means the same device and inode (a
//!   hard link or another spelling of the path is the same file).
//! * An output named by a symlink is written to the link's target (atomically, like any
//!   output); the link stays a link.
//! * The output's folder is tried before the work: a temporary file is created and removed in
//!   it, so a missing or read-only folder is an error at once, not after the render.
//! * A temporary `.octoray-NAME.PID.XXXXXX.partial` file is registered while it is written, so
//!   that a SIGINT or SIGTERM handler ([`remove_partials`]) can remove it, and one left by a run
//!   that was killed outright (its process gone) is removed by the next write to the same
//!   output.

use crate::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Symlinks followed before giving up (Linux's own limit for a path).
const MAX_LINKS: usize = 40;

/// A stale temporary file whose process may still run (pid reused, or another machine on a
/// shared folder) is still removed once it is this old: a write takes seconds.
const STALE_AFTER: std::time::Duration = std::time::Duration::from_secs(24 * 3600);

/// The file a write to `path` lands in: `path`, or where `path` is a symlink (or a chain of
/// them, possibly ending at a file that does not exist yet), the file it points to.
pub fn resolve_output(path: &Path) -> Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let target = std::fs::read_link(&p).map_err(|e| Error::io(&p, &e))?;
                p = match p.parent() {
                    Some(dir) if target.is_relative() => dir.join(target),
                    _ => target,
                };
            }
            _ => return Ok(p),
        }
    }
    Err(Error::file(path, format!("more than {MAX_LINKS} symlinks to follow (a loop?)")))
}

/// The folder a file `path` is created in.
pub fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Whether `a` and `b` name the same existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) else {
        return false;
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        ma.dev() == mb.dev() && ma.ino() == mb.ino()
    }
    #[cfg(not(unix))]
    {
        let _ = (ma, mb);
        matches!((std::fs::canonicalize(a), std::fs::canonicalize(b)), (Ok(x), Ok(y)) if x == y)
    }
}

/// Where the file `path` is or would be created: its folder, made absolute with every link
/// in it followed, and its name (None where the folder does not exist).
fn place_of(path: &Path) -> Option<PathBuf> {
    Some(std::fs::canonicalize(folder_of(path)).ok()?.join(path.file_name()?))
}

/// Whether `a` and `b` are the same file: the same existing file, or (one of them not there
/// yet) the same name in the same folder.
fn same_place(a: &Path, b: &Path) -> bool {
    same_file(a, b) || matches!((place_of(a), place_of(b)), (Some(x), Some(y)) if x == y)
}

/// Checks an output before the work that makes it, and returns the file it will be written to
/// ([`resolve_output`]): not one of `inputs` (`inputs_are` names them in the message: "the
/// scene's input files"; they may include the run's other outputs, which need not exist yet:
/// a file that is not there is compared by folder and name), not an existing directory or
/// other non-regular file, in a folder a file can be created in. `flag` names the option in
/// messages (`-o`, `--stats`).
pub fn check_output(path: &Path, flag: &str, inputs: &[PathBuf], inputs_are: &str) -> Result<PathBuf> {
    let target = resolve_output(path)?;
    if let Some(input) = inputs.iter().find(|i| same_place(&target, i)) {
        let via =
            if target != path { format!(" (through the symlink to {})", target.display()) } else { String::new() };
        return Err(Error::file(
            path,
            format!(
                "{flag} would replace {}{via}, one of {inputs_are}: refusing (choose another output file)",
                input.display()
            ),
        ));
    }
    if let Ok(m) = std::fs::metadata(&target)
        && !m.is_file()
    {
        let what = if m.is_dir() { "a directory" } else { "not a regular file" };
        return Err(Error::file(path, format!("{flag} names {what}: expected an output file name")));
    }
    probe_folder(folder_of(&target)).map_err(|e| Error::file(path, format!("{flag}: {e}")))?;
    Ok(target)
}

/// Creates and removes a temporary file in `dir`: whether an output can be written there.
pub fn probe_folder(dir: &Path) -> std::result::Result<(), String> {
    match std::fs::metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(format!("the folder {} does not exist", dir.display()));
        }
        Ok(m) if !m.is_dir() => return Err(format!("{} is not a folder", dir.display())),
        _ => {}
    }
    tempfile::Builder::new().prefix(".octoray-probe-").tempfile_in(dir).map(drop).map_err(|e| {
        // The OS's reason alone: tempfile's message adds the probe's own random name.
        let why =
            e.raw_os_error().map_or_else(|| e.kind().to_string(), |c| std::io::Error::from_raw_os_error(c).to_string());
        format!("cannot create a file in the folder {}: {why}", dir.display())
    })
}

/// Temporary files being written now, removed by [`remove_partials`].
static PARTIALS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn partials() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PARTIALS.lock().unwrap_or_else(|p| p.into_inner())
}

/// Registers a temporary file for [`remove_partials`].
pub fn register_partial(path: &Path) {
    partials().push(path.to_path_buf());
}

/// Forgets a temporary file (finished, or removed).
pub fn unregister_partial(path: &Path) {
    partials().retain(|p| p != path);
}

/// Removes every registered temporary file: what a SIGINT or SIGTERM handler calls before the
/// process ends.
pub fn remove_partials() {
    for p in partials().drain(..) {
        let _ = std::fs::remove_file(p);
    }
}

/// The name part of a temporary file for the output named `name` (at most 64 bytes of it, cut
/// at a character boundary).
fn partial_stem(name: &str) -> &str {
    let mut end = name.len().min(64);
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    &name[..end]
}

/// The prefix of the temporary files of output `target` made by process `pid`:
/// `.octoray-NAME.PID.` (tempfile adds six random characters and `.partial`).
pub fn partial_prefix(target: &Path, pid: u32) -> String {
    let name = target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    format!(".octoray-{}.{pid}.", partial_stem(&name))
}

/// The process id recorded in `file_name` if it is a temporary file of output `target`.
fn partial_pid(file_name: &str, target: &Path) -> Option<u32> {
    let name = target.file_name()?.to_string_lossy().into_owned();
    let rest = file_name.strip_prefix(".octoray-")?.strip_suffix(".partial")?;
    let rest = rest.strip_prefix(partial_stem(&name))?.strip_prefix('.')?;
    let (pid, random) = rest.split_once('.')?;
    (random.len() == 6 && !random.contains('.')).then_some(())?;
    pid.parse().ok().filter(|&p| p > 0)
}

/// Whether process `pid` exists on this machine.
fn process_alive(pid: u32) -> bool {
    #[cfg(unix)]
    {
        let Ok(pid) = libc::pid_t::try_from(pid) else { return false };
        // SAFETY: signal 0 only checks that the process exists and may be signalled.
        let r = unsafe { libc::kill(pid, 0) };
        r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
    }
}

/// Removes the temporary files a killed run left for output `target`: those whose process is
/// gone, and any older than a day. Returns how many were removed.
pub fn remove_stale_partials(target: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(folder_of(target)) else { return 0 };
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = partial_pid(&name.to_string_lossy(), target) else { continue };
        if pid == std::process::id() {
            continue;
        }
        let old = entry
            .metadata()
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age > STALE_AFTER);
        if (!process_alive(pid) || old) && std::fs::remove_file(entry.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partial_names_round_trip() {
        let t = Path::new("out/img.v2.png");
        let name = format!("{}AbC123.partial", partial_prefix(t, 4242));
        assert_eq!(name, ".octoray-img.v2.png.4242.AbC123.partial");
        assert_eq!(partial_pid(&name, t), Some(4242));
        assert_eq!(partial_pid(&name, Path::new("img.png")), None);
        assert_eq!(partial_pid(".octoray-img.v2.png.x.AbC123.partial", t), None);
        assert_eq!(partial_pid(".octoray-AbC123.partial", t), None);
        let long = "é".repeat(100);
        assert!(partial_prefix(Path::new(&long), 1).len() < 80);
    }
}
