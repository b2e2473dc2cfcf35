//! Atomic output directories: `biped walk --out DIR` leaves either the old complete DIR or the new
//! complete one, whenever it is interrupted.
//!
//! The new output is written into a staging directory beside DIR (`.DIR.partial-PID`) and swapped
//! in by one `renameat2(RENAME_EXCHANGE)` on Linux; elsewhere (and on file systems without the
//! exchange) the old DIR is first renamed to `.DIR.old-PID`, which the next run moves back should
//! the process die between the two renames. Staging left by a killed run is removed by the next
//! one. DIR is replaced as a whole, so it may hold only what `biped walk` writes.

use std::path::{Path, PathBuf};

/// Where a run's output goes, checked before any work is done.
pub struct OutputDir {
    dir: PathBuf,
    parent: PathBuf,
    name: String,
}

/// A staging directory; removed on drop unless committed.
pub struct Staging<'a> {
    target: &'a OutputDir,
    path: PathBuf,
    committed: bool,
}

fn io(p: &Path, e: std::io::Error) -> String {
    format!("{}: {e}", p.display())
}

/// Whether process `pid` is alive (a staging directory of a live run is left alone).
fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    #[cfg(unix)]
    {
        // signal 0: only the existence and permission checks
        let r = unsafe { libc::kill(pid as libc::pid_t, 0) };
        r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
    }
    #[cfg(not(unix))]
    {
        true
    }
}

impl OutputDir {
    /// Checks that `dir` can receive the output (`ours` says which names `biped walk` writes) and
    /// cleans what an interrupted earlier run left beside it.
    pub fn prepare(dir: &Path, ours: &dyn Fn(&str) -> bool) -> Result<OutputDir, String> {
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .filter(|n| n != "." && n != "..")
            .ok_or_else(|| {
                format!(
                    "--out {}: name a directory of its own (it is replaced as a whole)",
                    dir.display()
                )
            })?;
        let parent = match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !parent.is_dir() {
            return Err(format!(
                "--out {}: the directory {} does not exist",
                dir.display(),
                parent.display()
            ));
        }
        let out = OutputDir {
            dir: dir.to_path_buf(),
            parent,
            name,
        };
        out.recover()?;
        match std::fs::symlink_metadata(dir) {
            Err(_) => {}
            Ok(m) if !m.is_dir() => {
                return Err(format!(
                    "--out {}: exists and is not a directory",
                    dir.display()
                ))
            }
            Ok(_) => {
                let mut foreign = Vec::new();
                for e in std::fs::read_dir(dir).map_err(|e| io(dir, e))? {
                    let e = e.map_err(|e| io(dir, e))?;
                    let n = e.file_name().to_string_lossy().to_string();
                    let is_file = e.file_type().map(|t| t.is_file()).unwrap_or(false);
                    if !(is_file && ours(&n)) {
                        foreign.push(n);
                    }
                }
                if !foreign.is_empty() {
                    foreign.sort();
                    return Err(format!(
                        "--out {}: holds {} that biped walk does not write ({}); the directory is replaced as a whole, so choose another --out or move them",
                        dir.display(),
                        if foreign.len() == 1 { "an entry" } else { "entries" },
                        foreign.join(", ")
                    ));
                }
            }
        }
        // can we write beside it? (a read-only parent fails here, before the solve)
        let probe = out.sibling("probe");
        std::fs::create_dir(&probe).map_err(|e| io(&probe, e))?;
        std::fs::remove_dir(&probe).map_err(|e| io(&probe, e))?;
        Ok(out)
    }

    fn sibling(&self, kind: &str) -> PathBuf {
        self.parent
            .join(format!(".{}.{kind}-{}", self.name, std::process::id()))
    }

    /// Removes staging of dead runs; moves back an old DIR that a run died before replacing.
    fn recover(&self) -> Result<(), String> {
        let Ok(entries) = std::fs::read_dir(&self.parent) else {
            return Ok(());
        };
        let prefix = format!(".{}.", self.name);
        for e in entries.flatten() {
            let n = e.file_name().to_string_lossy().to_string();
            let Some(rest) = n.strip_prefix(&prefix) else {
                continue;
            };
            let Some((kind, pid)) = rest.rsplit_once('-') else {
                continue;
            };
            let Ok(pid) = pid.parse::<u32>() else {
                continue;
            };
            if !matches!(kind, "partial" | "old" | "probe") || alive(pid) {
                continue;
            }
            let path = e.path();
            if kind == "old" && !self.dir.exists() {
                std::fs::rename(&path, &self.dir).map_err(|e| io(&self.dir, e))?;
            } else {
                std::fs::remove_dir_all(&path).map_err(|e| io(&path, e))?;
            }
        }
        Ok(())
    }

    /// A fresh staging directory beside DIR.
    pub fn stage(&self) -> Result<Staging<'_>, String> {
        let path = self.sibling("partial");
        if path.exists() {
            std::fs::remove_dir_all(&path).map_err(|e| io(&path, e))?;
        }
        std::fs::create_dir(&path).map_err(|e| io(&path, e))?;
        Ok(Staging {
            target: self,
            path,
            committed: false,
        })
    }
}

#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let ca = CString::new(a.as_os_str().as_bytes())?;
    let cb = CString::new(b.as_os_str().as_bytes())?;
    // renameat2 by number: musl has no wrapper
    let r = unsafe {
        libc::syscall(
            libc::SYS_renameat2,
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> std::io::Result<()> {
    Err(std::io::Error::from(std::io::ErrorKind::Unsupported))
}

impl Staging<'_> {
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Puts the staged output in DIR's place.
    pub fn commit(mut self) -> Result<(), String> {
        let dir = &self.target.dir;
        if !dir.exists() {
            std::fs::rename(&self.path, dir).map_err(|e| io(dir, e))?;
        } else if exchange(&self.path, dir).is_ok() {
            // the staging path now holds the old output
            std::fs::remove_dir_all(&self.path).map_err(|e| io(&self.path, e))?;
        } else {
            let old = self.target.sibling("old");
            std::fs::rename(dir, &old).map_err(|e| io(dir, e))?;
            std::fs::rename(&self.path, dir).map_err(|e| io(dir, e))?;
            std::fs::remove_dir_all(&old).map_err(|e| io(&old, e))?;
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staging<'_> {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ours(n: &str) -> bool {
        n.ends_with(".txt")
    }

    #[test]
    fn replaces_as_a_whole_and_leaves_nothing_beside() {
        let root = std::env::temp_dir().join(format!("biped-out-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).unwrap();
        let dir = root.join("out");
        for round in 0..3 {
            let out = OutputDir::prepare(&dir, &ours).unwrap();
            let s = out.stage().unwrap();
            std::fs::write(s.path().join(format!("r{round}.txt")), "x").unwrap();
            s.commit().unwrap();
            let names: Vec<String> = std::fs::read_dir(&dir)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into())
                .collect();
            assert_eq!(names, vec![format!("r{round}.txt")]);
        }
        // a dropped (failed) staging leaves nothing
        {
            let out = OutputDir::prepare(&dir, &ours).unwrap();
            let s = out.stage().unwrap();
            std::fs::write(s.path().join("r9.txt"), "x").unwrap();
        }
        assert_eq!(std::fs::read_dir(&root).unwrap().count(), 1);
        // staging of a dead process is cleaned; an orphaned old DIR comes back
        std::fs::create_dir(root.join(".out.partial-999999999")).unwrap();
        std::fs::rename(&dir, root.join(".out.old-999999998")).unwrap();
        OutputDir::prepare(&dir, &ours).unwrap();
        assert!(dir.join("r2.txt").is_file());
        assert_eq!(std::fs::read_dir(&root).unwrap().count(), 1);
        // refusals, before any work
        std::fs::write(dir.join("notes.md"), "mine").unwrap();
        let e = OutputDir::prepare(&dir, &ours).err().unwrap();
        assert!(e.contains("notes.md"), "{e}");
        std::fs::write(root.join("file"), "").unwrap();
        assert!(OutputDir::prepare(&root.join("file"), &ours)
            .err()
            .unwrap()
            .contains("not a directory"));
        assert!(OutputDir::prepare(Path::new("."), &ours).is_err());
        std::fs::remove_dir_all(&root).unwrap();
    }
}
