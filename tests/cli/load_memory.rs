//! Loading a scene takes memory in proportion to the file: a small, stated multiple of its size
//! (docs/scene-format.md, "Memory"), measured as the peak resident set of `octoray info` on
//! large generated TOML and NFF scenes. (One test in its own binary: nothing else runs beside
//! the measured process.)

#[cfg(target_os = "linux")]
#[test]
fn loading_takes_a_bounded_multiple_of_the_file_size() {
    use std::fmt::Write;
    use std::process::{Command, Stdio};
    let dir = tempfile::tempdir().unwrap();
    let n = 400_000;
    let mut toml = String::from("[camera]\neye = [0, 0, 10]\nlook_at = [0, 0, 0]\n[materials.m]\n");
    let mut nff = String::from("v\nfrom 0 0 10\nat 0 0 0\nup 0 1 0\nangle 45\nresolution 8 6\nf 1 1 1 1 0 0 0 0\n");
    for i in 0..n {
        let (x, y, z) = ((i % 97) as f32 * 0.1, (i % 89) as f32 * 0.1, (i % 83) as f32 * 0.1);
        writeln!(toml, "[[spheres]]\ncenter = [{x}, {y}, {z}]\nradius = 0.01\nmaterial = \"m\"").unwrap();
        writeln!(toml, "[[lights]]\ntype = \"point\"\nposition = [{x}, {y}, {z}]\ncolor = 0.001").unwrap();
        writeln!(nff, "s {x} {y} {z} 0.01\nl {x} {y} {z}").unwrap();
    }
    // The documented bounds: the text itself, the index of its tables (TOML: 16 bytes an
    // element) or lines (NFF: 12 bytes a line), and the scene; plus the program itself.
    for (name, text, multiple) in [("big.toml", &toml, 3), ("big.nff", &nff, 4)] {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        // Waited for with wait4 below, which also gives the child's peak memory.
        #[allow(clippy::zombie_processes)]
        let child = Command::new(env!("CARGO_BIN_EXE_octoray"))
            .arg("info")
            .arg(&path)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let mut status = 0;
        // SAFETY: an all-zero rusage is valid; wait4 fills it for the child this test started.
        let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
        let pid = child.id() as libc::pid_t;
        // SAFETY: waiting for our own child; status and usage point at live locals.
        let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
        assert_eq!(r, pid);
        assert!(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0, "{name}: status {status}");
        let peak = usage.ru_maxrss as u64 * 1024; // KiB on Linux
        let file = text.len() as u64;
        let bound = multiple * file + (16 << 20);
        eprintln!("{name}: {} MB file, {} MB peak", file >> 20, peak >> 20);
        assert!(
            peak <= bound,
            "{name}: peak {} MB for a {} MB file (bound {} MB)",
            peak >> 20,
            file >> 20,
            bound >> 20
        );
    }
}
