//! Where an export reads its labelled trials from.

use std::path::PathBuf;

use mocap_io::Trial;

/// Where an export reads its labelled trials from.
pub trait TrialSource {
    /// Number of trials.
    fn count(&self) -> usize;
    /// The path (or name) recorded for trial `i` in the manifest.
    fn path(&self, i: usize) -> String;
    /// Loads trial `i` (called once per pass).
    fn load(&mut self, i: usize) -> Result<Trial, mocap_io::Error>;
}

/// Trials read from files with [`mocap_io::read_trial`].
#[derive(Debug, Clone)]
pub struct FileSource {
    /// The trial files.
    pub paths: Vec<PathBuf>,
}

impl TrialSource for FileSource {
    fn count(&self) -> usize {
        self.paths.len()
    }
    fn path(&self, i: usize) -> String {
        self.paths
            .get(i)
            .map(|p| p.display().to_string())
            .unwrap_or_default()
    }
    fn load(&mut self, i: usize) -> Result<Trial, mocap_io::Error> {
        match self.paths.get(i) {
            Some(p) => mocap_io::read_trial(p),
            None => Err(mocap_io::Error::invalid("trial", format!("no trial {i}"))),
        }
    }
}

/// Trials already in memory, with the names recorded in the manifest.
#[derive(Debug, Clone, Default)]
pub struct MemorySource {
    /// (name, trial) pairs.
    pub trials: Vec<(String, Trial)>,
}

impl TrialSource for MemorySource {
    fn count(&self) -> usize {
        self.trials.len()
    }
    fn path(&self, i: usize) -> String {
        self.trials.get(i).map(|t| t.0.clone()).unwrap_or_default()
    }
    fn load(&mut self, i: usize) -> Result<Trial, mocap_io::Error> {
        self.trials
            .get(i)
            .map(|t| t.1.clone())
            .ok_or_else(|| mocap_io::Error::invalid("trial", format!("no trial {i}")))
    }
}
