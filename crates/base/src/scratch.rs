//! A scratch folder for tests and examples that leaves nothing behind once they pass.

use std::path::{Path, PathBuf};

/// A folder made afresh under the system's temporary folder, named by a tag and the process
/// id, and removed with its files when dropped — except while a panic unwinds, so that a failed
/// test keeps its outputs for a look (the panic message names nothing else to look at).
///
/// ```
/// let path = {
///     let dir = entrain_base::scratch::Scratch::new("doc");
///     std::fs::write(dir.join("a.txt"), "kept while in use")?;
///     assert!(dir.join("a.txt").exists());
///     dir.to_path_buf()
/// };
/// assert!(!path.exists());
/// # Ok::<(), std::io::Error>(())
/// ```
#[derive(Debug)]
pub struct Scratch(PathBuf);

impl Scratch {
    /// `entrain-{tag}-{process id}` under [`std::env::temp_dir`], emptied if it was there.
    ///
    /// # Panics
    /// When the folder cannot be made: a test has nothing to run in without it.
    pub fn new(tag: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("entrain-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        if let Err(e) = std::fs::create_dir_all(&dir) {
            panic!("cannot make the scratch folder {}: {e}", dir.display());
        }
        Self(dir)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;

    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}
