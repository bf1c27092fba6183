//! Which files a graph may read. Graph files travel: a farm runs files it did not write, and a
//! graph that names `/etc/shadow` as a texture, or `../../secret.exr` as an image, must not get
//! it. By default a graph may read any regular file; a sandboxed run reads only under the
//! directories it was given (the graph file's own, and those the user names).

use crate::io::not_a_regular_file;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum ReadPolicy {
    /// Any regular file.
    #[default]
    Anywhere,
    /// Only regular files under these directories (canonical: symbolic links resolved), after
    /// resolving the file's own links and `..`, so that neither leads out of them.
    Under(Vec<PathBuf>),
}

impl ReadPolicy {
    /// Reads only under `dirs`. Each must be an existing directory.
    pub fn sandbox<P: AsRef<Path>>(dirs: impl IntoIterator<Item = P>) -> Result<Self, String> {
        let roots = dirs
            .into_iter()
            .map(|d| {
                let d = d.as_ref();
                let dir = if d.as_os_str().is_empty() { Path::new(".") } else { d };
                match dir.canonicalize() {
                    Ok(c) if c.is_dir() => Ok(c),
                    Ok(_) => Err(format!("`{}` is not a directory", dir.display())),
                    Err(e) => Err(format!("cannot use `{}` as a directory to read from: {e}", dir.display())),
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(ReadPolicy::Under(roots))
    }

    /// Why a graph may not read `path`, if it may not: it is not a regular file, or it lies
    /// outside the sandbox's directories.
    pub fn problem(&self, path: &Path) -> Option<String> {
        if let Some(problem) = not_a_regular_file(path) {
            return Some(problem);
        }
        let ReadPolicy::Under(roots) = self else { return None };
        let inside = path.canonicalize().is_ok_and(|real| roots.iter().any(|root| real.starts_with(root)));
        (!inside).then(|| {
            let dirs: Vec<String> = roots.iter().map(|r| format!("`{}`", r.display())).collect();
            format!("is outside the directories this sandboxed run may read ({}); name its directory with `--allow-read DIR` to allow it", dirs.join(", "))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sandbox_reads_under_its_directories_only() {
        let root = tempfile::tempdir().unwrap();
        let (inside, outside) = (root.path().join("graphs"), root.path().join("elsewhere"));
        std::fs::create_dir_all(inside.join("sub")).unwrap();
        std::fs::create_dir_all(&outside).unwrap();
        for f in [inside.join("a.png"), inside.join("sub/b.png"), outside.join("c.png")] {
            std::fs::write(f, b"x").unwrap();
        }
        let policy = ReadPolicy::sandbox([&inside]).unwrap();
        assert_eq!(policy.problem(&inside.join("a.png")), None);
        assert_eq!(policy.problem(&inside.join("sub/b.png")), None);
        // `..` out of the directory, and an absolute path elsewhere, are refused.
        let escaped = policy.problem(&inside.join("sub/../../elsewhere/c.png")).expect("`..` leads out");
        assert!(escaped.contains("outside the directories") && escaped.contains("--allow-read"), "{escaped}");
        assert!(policy.problem(&outside.join("c.png")).is_some());
        // Other directories are allowed when named.
        assert_eq!(ReadPolicy::sandbox([&inside, &outside]).unwrap().problem(&outside.join("c.png")), None);
        // A missing file is reported as missing, inside or out; anywhere reads everything regular.
        assert_eq!(policy.problem(&inside.join("missing.png")).as_deref(), Some("does not exist"));
        assert_eq!(ReadPolicy::Anywhere.problem(&outside.join("c.png")), None);
        assert!(ReadPolicy::sandbox([inside.join("a.png")]).unwrap_err().contains("not a directory"));
    }

    #[cfg(unix)]
    #[test]
    fn a_symbolic_link_out_of_the_sandbox_is_refused() {
        let root = tempfile::tempdir().unwrap();
        let inside = root.path().join("graphs");
        std::fs::create_dir_all(&inside).unwrap();
        std::fs::write(root.path().join("secret.png"), b"x").unwrap();
        std::os::unix::fs::symlink(root.path().join("secret.png"), inside.join("innocent.png")).unwrap();
        let policy = ReadPolicy::sandbox([&inside]).unwrap();
        assert!(policy.problem(&inside.join("innocent.png")).is_some_and(|p| p.contains("outside")));
    }
}
