//! Running the network over a subset of a trial's labelling windows: features in
//! batches, probabilities into the rows of the windows run.

use std::time::Instant;

use mocap_features::{FeatureExtractor, Prepared, Window};

use super::{ms, Labeler, Timings};
use crate::error::Result;
use crate::fused::Output;

impl Labeler {
    /// Runs the network over the windows `wins[i]` for `i` in `which` (ascending) and
    /// writes their probabilities into rows `i` of `probs`. The neighbours are read from
    /// `among` when given ([`FeatureExtractor::compute_among`]), else from `prepared`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn run_subset(
        &self,
        prepared: &Prepared,
        among: Option<&Prepared>,
        wins: &[Window],
        which: &[usize],
        extractor: &mut FeatureExtractor,
        probs: &mut [f32],
        tm: &mut Timings,
    ) -> Result<()> {
        let c = self.model.meta().architecture.classes;
        if which.len() == wins.len() {
            return self.run_network(prepared, among, wins, extractor, probs, tm);
        }
        let sub: Vec<Window> = which.iter().map(|&i| wins[i]).collect();
        let mut p = vec![0f32; sub.len() * c];
        self.run_network(prepared, among, &sub, extractor, &mut p, tm)?;
        for (&i, row) in which.iter().zip(p.chunks_exact(c)) {
            probs[i * c..(i + 1) * c].copy_from_slice(row);
        }
        Ok(())
    }

    /// Computes the features of `wins` and runs the network over them in batches,
    /// writing `wins.len() x classes` probabilities into `probs`; adds to the feature and
    /// network timings.
    fn run_network(
        &self,
        prepared: &Prepared,
        among: Option<&Prepared>,
        wins: &[Window],
        extractor: &mut FeatureExtractor,
        probs: &mut [f32],
        tm: &mut Timings,
    ) -> Result<()> {
        let a = &self.model.meta().architecture;
        let (t, f, c) = (self.cfg.window, a.input_size, a.classes);
        let batch = self.settings.network.batch.min(wins.len().max(1));
        let mut x = vec![0f32; batch * t * f];
        let mut lengths = Vec::with_capacity(batch);
        for (ws, out) in wins.chunks(batch).zip(probs.chunks_mut(batch * c)) {
            let tf = Instant::now();
            let xs = &mut x[..ws.len() * t * f];
            extractor.compute_among(prepared, among.unwrap_or(prepared), ws, xs)?;
            tm.features_ms += ms(tf);
            let tn = Instant::now();
            lengths.clear();
            lengths.extend(ws.iter().map(|w| w.len()));
            let mut run = || {
                self.model.run(
                    self.settings.network.backend,
                    xs,
                    &lengths,
                    t,
                    out,
                    Output::Probs,
                )
            };
            match &self.pool {
                Some(pool) => pool.install(run)?,
                None => run()?,
            }
            tm.network_ms += ms(tn);
        }
        Ok(())
    }
}
