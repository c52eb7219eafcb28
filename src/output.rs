//! Writing result files so that a reader never sees half a file, nor half a run: a run's files
//! are gathered in memory, written into a temporary sibling of the output folder
//! (`.<name>.partial-<pid>`) and moved into place only when every one of them was written; a
//! failure leaves the output folder as it was and removes the temporary.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Why output could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("cannot create output folder {path}: {source}")]
    CreateDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    let dir = dir.unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let err = |source| OutputError::Write {
        path: path.to_path_buf(),
        source,
    };
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(err)
}

/// Fails before a long run, not after it, when `dir` could not be created and written: the
/// nearest existing ancestor must be a folder in which a file can be created. Leaves nothing
/// behind (the probe file is removed, no folder is created).
pub fn check_writable(dir: &Path) -> Result<(), OutputError> {
    let fail = |source| OutputError::CreateDir {
        path: dir.to_path_buf(),
        source,
    };
    let mut base = dir;
    let base = loop {
        match std::fs::metadata(base) {
            Ok(m) if m.is_dir() => break base,
            Ok(_) => {
                return Err(fail(std::io::Error::new(
                    std::io::ErrorKind::NotADirectory,
                    format!("{} is a file", base.display()),
                )));
            }
            Err(_) => match base.parent() {
                Some(p) if !p.as_os_str().is_empty() => base = p,
                _ => break Path::new("."),
            },
        }
    };
    let probe = base.join(format!(".gelcad-write-check-{}", std::process::id()));
    std::fs::File::create(&probe).map_err(fail)?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Files of one run, collected before anything touches the disk.
#[derive(Debug, Default, Clone)]
pub struct Artifacts {
    files: Vec<(String, Vec<u8>)>,
}

impl Artifacts {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a file by name relative to the output folder (replacing one of the same name).
    pub fn add(&mut self, name: impl Into<String>, bytes: Vec<u8>) {
        let name = name.into();
        self.files.retain(|(n, _)| *n != name);
        self.files.push((name, bytes));
    }

    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.files.iter().map(|(n, _)| n.as_str())
    }

    pub fn get(&self, name: &str) -> Option<&[u8]> {
        self.files
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, b)| b.as_slice())
    }

    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    /// Writes every file into `dir` (created if missing), all or none: the files go into a
    /// temporary sibling folder first; a new `dir` is that folder renamed, an existing one
    /// receives each file by rename once every target was checked to be free of folders. On
    /// failure `dir` is as it was (files replaced so far are put back) and the temporary is
    /// removed. Returns the paths written.
    pub fn write_to(&self, dir: &Path) -> Result<Vec<PathBuf>, OutputError> {
        let create = |path: &Path| {
            std::fs::create_dir_all(path).map_err(|source| OutputError::CreateDir {
                path: path.to_path_buf(),
                source,
            })
        };
        let exists = dir.exists();
        // The temporary is a sibling of `dir` (same file system: renames do not copy); `.` or
        // `/` have no name and no sibling, so theirs goes inside them.
        let (parent, name) = match (dir.file_name(), exists) {
            (Some(n), _) => (
                dir.parent()
                    .filter(|p| !p.as_os_str().is_empty())
                    .unwrap_or(Path::new("."))
                    .to_path_buf(),
                n.to_string_lossy().into_owned(),
            ),
            (None, _) => (dir.to_path_buf(), "gelcad".to_string()),
        };
        // Folders this call creates on the way to `dir`, removed again if it fails.
        let missing: Vec<PathBuf> = parent
            .ancestors()
            .take_while(|a| !a.as_os_str().is_empty() && !a.exists())
            .map(Path::to_path_buf)
            .collect();
        create(&parent)?;
        let tmp = parent.join(format!(".{name}.partial-{}", std::process::id()));
        let result = self.stage(&tmp).and_then(|()| {
            if exists {
                self.merge(&tmp, dir)
            } else {
                std::fs::rename(&tmp, dir).map_err(|source| OutputError::Write {
                    path: dir.to_path_buf(),
                    source,
                })
            }
        });
        let _ = std::fs::remove_dir_all(&tmp);
        if result.is_err() {
            for m in &missing {
                let _ = std::fs::remove_dir(m);
            }
        }
        result.map(|()| self.files.iter().map(|(n, _)| dir.join(n)).collect())
    }

    /// Writes every file into the fresh folder `tmp`.
    fn stage(&self, tmp: &Path) -> Result<(), OutputError> {
        let _ = std::fs::remove_dir_all(tmp);
        for (name, bytes) in &self.files {
            let path = tmp.join(name);
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent).map_err(|source| OutputError::CreateDir {
                    path: parent.to_path_buf(),
                    source,
                })?;
            }
            let err = |source| OutputError::Write {
                path: path.clone(),
                source,
            };
            let mut f = std::fs::File::create(&path).map_err(err)?;
            f.write_all(bytes).map_err(err)?;
            f.sync_all().map_err(err)?;
        }
        Ok(())
    }

    /// Moves the staged files of `tmp` into the existing folder `dir`: first checks that no
    /// target is a folder (or under a file), then renames each, keeping the file it replaces
    /// in `tmp/.old/` so that a failure can put everything back.
    fn merge(&self, tmp: &Path, dir: &Path) -> Result<(), OutputError> {
        let blocked = |path: &Path, why: &str| OutputError::Write {
            path: path.to_path_buf(),
            source: std::io::Error::other(why.to_string()),
        };
        for (name, _) in &self.files {
            let target = dir.join(name);
            if target.is_dir() {
                return Err(blocked(&target, "a folder of that name is in the way"));
            }
            let mut up = target.parent();
            while let Some(p) = up.filter(|p| *p != dir) {
                if p.exists() && !p.is_dir() {
                    return Err(blocked(p, "a file of that name is in the way of a folder"));
                }
                up = p.parent();
            }
        }
        let old = tmp.join(".old");
        // (target, its previous content's copy in `old`, if any); folders created in `dir`.
        let mut done: Vec<(PathBuf, Option<PathBuf>)> = Vec::new();
        let mut made: Vec<PathBuf> = Vec::new();
        let mut step = |name: &str| -> std::io::Result<()> {
            let target = dir.join(name);
            if let Some(parent) = target.parent() {
                let new: Vec<PathBuf> = parent
                    .ancestors()
                    .take_while(|a| !a.exists())
                    .map(Path::to_path_buf)
                    .collect();
                std::fs::create_dir_all(parent)?;
                made.extend(new);
            }
            let kept = if target.exists() {
                let k = old.join(name);
                std::fs::create_dir_all(k.parent().unwrap_or(&old))?;
                std::fs::rename(&target, &k)?;
                Some(k)
            } else {
                None
            };
            done.push((target.clone(), kept));
            std::fs::rename(tmp.join(name), &target)
        };
        let mut failure = None;
        for (name, _) in &self.files {
            if let Err(source) = step(name) {
                failure = Some(OutputError::Write {
                    path: dir.join(name),
                    source,
                });
                break;
            }
        }
        let Some(failure) = failure else {
            return Ok(());
        };
        for (target, kept) in done.iter().rev() {
            let _ = std::fs::remove_file(target);
            if let Some(k) = kept {
                let _ = std::fs::rename(k, target);
            }
        }
        for m in made.iter().rev() {
            let _ = std::fs::remove_dir(m);
        }
        Err(failure)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_writable_refuses_a_file_in_the_path_and_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("f");
        std::fs::write(&file, b"x").unwrap();
        for bad in [file.clone(), file.join("sub")] {
            let e = check_writable(&bad).unwrap_err().to_string();
            assert!(e.contains("cannot create output folder"), "{e}");
        }
        check_writable(&dir.path().join("new/deeper")).unwrap();
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("f")]);
    }

    fn listing(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = walk(dir, Path::new(""));
        names.sort();
        names
    }

    fn walk(root: &Path, rel: &Path) -> Vec<String> {
        let mut out = Vec::new();
        for e in std::fs::read_dir(root.join(rel)).unwrap() {
            let e = e.unwrap();
            let r = rel.join(e.file_name());
            out.push(r.display().to_string());
            if e.file_type().unwrap().is_dir() {
                out.extend(walk(root, &r));
            }
        }
        out
    }

    fn three() -> Artifacts {
        let mut a = Artifacts::new();
        a.add("a.json", b"new a".to_vec());
        a.add("sub/b.csv", b"new b".to_vec());
        a.add("c.png", b"new c".to_vec());
        a
    }

    #[test]
    fn a_run_into_a_new_folder_is_all_there_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("deep/out");
        three().write_to(&out).unwrap();
        assert_eq!(
            listing(dir.path()),
            [
                "deep",
                "deep/out",
                "deep/out/a.json",
                "deep/out/c.png",
                "deep/out/sub",
                "deep/out/sub/b.csv"
            ]
        );
        assert_eq!(std::fs::read(out.join("sub/b.csv")).unwrap(), b"new b");
    }

    #[test]
    fn a_failed_run_leaves_an_existing_folder_as_it_was() {
        // A folder where the last file goes: the first two used to be written before the third
        // failed. Now nothing changes, the old file stays and no temporary is left.
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        std::fs::create_dir_all(out.join("c.png")).unwrap();
        std::fs::write(out.join("a.json"), b"old a").unwrap();
        let before = listing(dir.path());
        let e = three().write_to(&out).unwrap_err().to_string();
        assert!(e.contains("c.png") && e.contains("in the way"), "{e}");
        assert_eq!(listing(dir.path()), before);
        assert_eq!(std::fs::read(out.join("a.json")).unwrap(), b"old a");
        // Into the existing folder, replacing its file, when nothing is in the way.
        std::fs::remove_dir(out.join("c.png")).unwrap();
        three().write_to(&out).unwrap();
        assert_eq!(std::fs::read(out.join("a.json")).unwrap(), b"new a");
        assert_eq!(
            listing(dir.path()),
            ["out", "out/a.json", "out/c.png", "out/sub", "out/sub/b.csv"]
        );
    }

    #[test]
    fn a_failed_run_into_a_new_folder_creates_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let mut a = three();
        // A file and a folder of one name: staging fails at the second.
        a.add("a.json/x", b"".to_vec());
        assert!(a.write_to(&dir.path().join("new/out")).is_err());
        assert!(listing(dir.path()).is_empty(), "{:?}", listing(dir.path()));
    }

    #[test]
    fn atomic_write_leaves_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.json");
        write_atomic(&path, b"{}").unwrap();
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.json")]);
        assert_eq!(std::fs::read(&path).unwrap(), b"{}");
    }

    #[test]
    fn failed_write_keeps_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.json");
        std::fs::write(&path, b"old").unwrap();
        // A directory where the temporary file would go makes the write fail.
        let tmp = dir
            .path()
            .join(format!(".a.json.tmp-{}", std::process::id()));
        std::fs::create_dir(&tmp).unwrap();
        assert!(write_atomic(&path, b"new").is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
    }
}
