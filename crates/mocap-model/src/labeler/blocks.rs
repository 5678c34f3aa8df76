//! Long trials labelled block by block: memory bounded by a block, not by the trial.
//!
//! The trial's frames are cut into equal cores of at most
//! [`BlockSettings::frames`](crate::settings::BlockSettings::frames); each block is its core
//! with [`BlockSettings::margin_s`](crate::settings::BlockSettings::margin_s) of context on
//! each side, and is labelled as a trial of its own (pieces, features, network passes,
//! assignment). A block's pieces are parts of the whole trial's pieces; each whole piece
//! takes the label its parts vote for over the frames of the cores that hold them (a
//! part's frames in a margin do not vote), weighted by the part's confidence. Two
//! overlapping pieces that end up with one label (blocks that disagreed) keep it on the
//! one with more evidence, unless a block found them a ghost pair.

use mocap_features::{find_pieces, Piece};
use mocap_io::Trial;

use super::{ms, Labeler, MarkerRun, Timings};
use crate::assign::{pieces_by_label, Assignment, Span};
use crate::calibration::Evidence;
use crate::error::Result;
use crate::input::PieceIndex;
use crate::settings::BlockSettings;

/// One block: frames `start..end` are labelled, frames `core_start..core_end` vote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Block {
    pub start: usize,
    pub end: usize,
    pub core_start: usize,
    pub core_end: usize,
}

/// The blocks of a trial of `frames` frames at `rate` Hz: one block of the whole trial
/// when it is no longer than a core and its two margins (or blocks are off).
pub(super) fn plan(frames: usize, rate: f64, s: &BlockSettings) -> Vec<Block> {
    let whole = vec![Block {
        start: 0,
        end: frames,
        core_start: 0,
        core_end: frames,
    }];
    if s.frames == 0 {
        return whole;
    }
    let margin = (s.margin_s * rate).ceil().max(0.0) as usize;
    if frames <= s.frames + 2 * margin {
        return whole;
    }
    let n = frames.div_ceil(s.frames);
    let core = frames.div_ceil(n);
    (0..n)
        .map(|k| {
            let core_start = k * core;
            let core_end = ((k + 1) * core).min(frames);
            Block {
                start: core_start.saturating_sub(margin),
                end: (core_end + margin).min(frames),
                core_start,
                core_end,
            }
        })
        .filter(|b| b.core_start < b.core_end)
        .collect()
}

/// What the blocks said of one whole piece: per label, the confidence-weighted core
/// frames and the frames, and the evidence summed over those frames.
#[derive(Debug, Clone, Default)]
struct Ballot {
    /// Core frames of the piece seen by a block.
    frames: f64,
    /// (label, confidence x frames, frames, evidence x frames).
    votes: Vec<(usize, f64, f64, [f64; 3])>,
}

impl Ballot {
    fn add(&mut self, label: Option<usize>, conf: f32, ev: &Evidence, n: f64) {
        self.frames += n;
        let Some(l) = label else {
            return;
        };
        let i = match self.votes.iter().position(|v| v.0 == l) {
            Some(i) => i,
            None => {
                self.votes.push((l, 0.0, 0.0, [0.0; 3]));
                self.votes.len() - 1
            }
        };
        let v = &mut self.votes[i];
        v.1 += conf as f64 * n;
        v.2 += n;
        let e = [ev.mean_prob, ev.rival_prob, ev.contest];
        for (s, x) in v.3.iter_mut().zip(e) {
            *s += x as f64 * n;
        }
    }

    /// The label with the most confidence-weighted frames, its vote share over all the
    /// piece's frames, and its mean evidence.
    fn winner(&self) -> Option<(usize, f32, Evidence)> {
        let v = self
            .votes
            .iter()
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))?;
        let share = if self.frames > 0.0 {
            v.1 / self.frames
        } else {
            0.0
        };
        let mean = |k: usize| (v.3[k] / v.2.max(1.0)) as f32;
        let evidence = Evidence {
            vote: share as f32,
            mean_prob: mean(0),
            rival_prob: mean(1),
            contest: mean(2),
            ..Evidence::default()
        };
        Some((v.0, share as f32, evidence))
    }
}

/// Labels `markers` block by block (`plan` from [`plan`], more than one block) and
/// merges the blocks' labels into one run over the whole trial's pieces. The merged
/// assignment has no per-frame choices (`frames` is empty); its ghosts, demotions, links
/// and rigid-check changes are the blocks', on the whole trial's pieces.
pub(super) fn label_in_blocks(
    labeler: &Labeler,
    markers: &Trial,
    plan: &[Block],
) -> Result<MarkerRun> {
    let t0 = std::time::Instant::now();
    let pieces = find_pieces(markers, labeler.cfg.max_gap);
    let index = PieceIndex::new(&pieces, markers.n_points());
    let mut ballots = vec![Ballot::default(); pieces.len()];
    let mut timings = Timings {
        preprocess_ms: ms(t0),
        ..Timings::default()
    };
    let mut merged = Assignment::default();
    let (mut windows, mut all_windows, mut refined, mut pass_windows) = (0, 0, 0, 0);
    let mut absent_regions: Vec<String> = Vec::new();
    let mut excluded: Vec<usize> = Vec::new();
    let mut ghosts = Vec::new();
    for b in plan {
        let sub = markers.select_frames(b.start, b.end);
        let run = labeler.label_markers(&sub)?;
        drop(sub);
        // A block's piece is part of the whole piece holding its first frame.
        let whole: Vec<Option<usize>> = run
            .pieces
            .iter()
            .map(|p| index.at(p.source, b.start + p.first))
            .collect();
        let a = &run.assignment;
        for (i, p) in run.pieces.iter().enumerate() {
            let Some(g) = whole[i] else { continue };
            let (first, last) = (b.start + p.first, b.start + p.last);
            let lo = first.max(b.core_start);
            let hi = (last + 1).min(b.core_end);
            if hi > lo {
                let ev = a.evidence.get(i).copied().unwrap_or_default();
                ballots[g].add(a.label[i], a.confidence[i], &ev, (hi - lo) as f64);
            }
        }
        let map = |v: &[usize]| v.iter().filter_map(|&i| whole[i]).collect::<Vec<_>>();
        for &(x, y) in &a.ghosts {
            if let (Some(x), Some(y)) = (whole[x], whole[y]) {
                if x != y {
                    ghosts.push((x.min(y), x.max(y)));
                }
            }
        }
        merged.demoted.extend(map(&a.demoted));
        merged.linked.extend(map(&a.linked));
        merged.rigid.rejected.extend(map(&a.rigid.rejected));
        merged.rigid.relabelled.extend(map(&a.rigid.relabelled));
        merged.rigid.changed.extend(map(&a.rigid.changed));
        crate::assign::rigid::StaticAgreement::add_to(
            a.rigid.static_agreement,
            &mut merged.rigid.static_agreement,
        );
        merged.rounds = merged.rounds.max(a.rounds);
        windows += run.windows;
        all_windows += run.all_windows;
        refined += run.refined_windows;
        pass_windows += run.pass_windows;
        for r in &run.absent_regions {
            if !absent_regions.contains(r) {
                absent_regions.push(r.clone());
            }
        }
        excluded.extend_from_slice(&run.excluded);
        add_timings(&mut timings, &run.timings);
    }
    let t1 = std::time::Instant::now();
    let n = pieces.len();
    merged.label = vec![None; n];
    merged.confidence = vec![0.0; n];
    merged.evidence = vec![Evidence::default(); n];
    for (g, ballot) in ballots.iter().enumerate() {
        if let Some((l, share, ev)) = ballot.winner() {
            merged.label[g] = Some(l);
            merged.confidence[g] = share;
            merged.evidence[g] = ev;
        }
    }
    ghosts.sort_unstable();
    ghosts.dedup();
    // A pair stays a ghost pair only when both kept the label the block gave them.
    ghosts.retain(|&(x, y)| merged.label[x].is_some() && merged.label[x] == merged.label[y]);
    merged.ghosts = ghosts;
    resolve_duplicates(&mut merged, &pieces, labeler.model.meta().n_markers());
    for v in [
        &mut merged.demoted,
        &mut merged.linked,
        &mut merged.rigid.rejected,
        &mut merged.rigid.relabelled,
        &mut merged.rigid.changed,
    ] {
        let mut seen = vec![false; n];
        v.retain(|&p| !std::mem::replace(&mut seen[p], true));
    }
    timings.assignment_ms += ms(t1);
    Ok(MarkerRun {
        pieces,
        assignment: merged,
        windows,
        all_windows,
        refined_windows: refined,
        pass_windows,
        timings,
        blocks: plan.len(),
        absent_regions,
        excluded: {
            excluded.sort_unstable();
            excluded.dedup();
            excluded
        },
    })
}

/// Sums the stage times of a block into the run's.
fn add_timings(total: &mut Timings, t: &Timings) {
    total.read_ms += t.read_ms;
    total.preprocess_ms += t.preprocess_ms;
    total.features_ms += t.features_ms;
    total.network_ms += t.network_ms;
    total.assignment_ms += t.assignment_ms;
}

/// Of two overlapping pieces with one label that are not a ghost pair, the one with less
/// evidence (confidence x frames) loses the label and is listed as demoted; until no
/// such pair is left.
fn resolve_duplicates(a: &mut Assignment, pieces: &[Piece], n_labels: usize) {
    let spans: Vec<Span> = pieces.iter().map(Span::from).collect();
    let weight = |a: &Assignment, p: usize| a.confidence[p] as f64 * spans[p].len() as f64;
    for ps in pieces_by_label(&a.label, &spans, n_labels) {
        // `ps` is sorted by first frame; the pieces holding the label so far.
        let mut kept: Vec<usize> = Vec::new();
        for p in ps {
            let mut lost = false;
            let mut i = 0;
            while i < kept.len() {
                let q = kept[i];
                let ghost = a.ghosts.binary_search(&(q.min(p), q.max(p))).is_ok();
                if !ghost && spans[q].overlaps(&spans[p]) {
                    if weight(a, p) > weight(a, q) {
                        a.label[q] = None;
                        a.demoted.push(q);
                        kept.swap_remove(i);
                        continue;
                    }
                    a.label[p] = None;
                    a.demoted.push(p);
                    lost = true;
                    break;
                }
                i += 1;
            }
            if !lost {
                kept.push(p);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cores are equal, cover every frame once and hold at most the block frames;
    /// the margins reach past them by the margin's frames, within the trial.
    #[test]
    fn cores_partition_the_trial() {
        let s = BlockSettings {
            frames: 1000,
            margin_s: 2.0,
        };
        assert_eq!(plan(1400, 100.0, &s).len(), 1, "a core and its margins");
        assert_eq!(plan(1401, 100.0, &s).len(), 2);
        let blocks = plan(10_001, 100.0, &s);
        assert_eq!(blocks.len(), 11);
        let mut next = 0;
        for b in &blocks {
            assert_eq!(b.core_start, next);
            assert!(b.core_end - b.core_start <= 1000);
            assert_eq!(b.start, b.core_start.saturating_sub(200));
            assert_eq!(b.end, (b.core_end + 200).min(10_001));
            next = b.core_end;
        }
        assert_eq!(next, 10_001);
        let off = BlockSettings { frames: 0, ..s };
        assert_eq!(plan(1_000_000, 100.0, &off).len(), 1);
    }

    /// The winner is the label with the most confidence-weighted frames; its share
    /// counts the frames where no block labelled the piece.
    #[test]
    fn the_ballot_weighs_confidence_by_frames() {
        let mut b = Ballot::default();
        let ev = Evidence::default();
        b.add(Some(3), 0.9, &ev, 100.0);
        b.add(Some(5), 0.5, &ev, 150.0);
        b.add(None, 0.0, &ev, 50.0);
        let (l, share, _) = b.winner().unwrap();
        assert_eq!(l, 3);
        assert!((share - 90.0 / 300.0).abs() < 1e-6);
        assert!(Ballot::default().winner().is_none());
    }

    /// Two overlapping pieces of one label: the one with more evidence keeps it; a ghost
    /// pair keeps both; pieces that follow each other keep theirs.
    #[test]
    fn duplicates_keep_the_stronger_piece() {
        let piece = |first, last| Piece {
            source: 0,
            first,
            last,
        };
        let pieces = [piece(0, 99), piece(50, 149), piece(150, 199), piece(0, 99)];
        let mut a = Assignment {
            label: vec![Some(0), Some(0), Some(0), Some(1)],
            confidence: vec![0.9, 0.5, 0.8, 0.7],
            ..Assignment::default()
        };
        resolve_duplicates(&mut a, &pieces, 2);
        assert_eq!(a.label, vec![Some(0), None, Some(0), Some(1)]);
        assert_eq!(a.demoted, vec![1]);
        let mut g = Assignment {
            label: vec![Some(0), Some(0), Some(0), Some(1)],
            confidence: vec![0.9, 0.5, 0.8, 0.7],
            ghosts: vec![(0, 1)],
            ..Assignment::default()
        };
        resolve_duplicates(&mut g, &pieces, 2);
        assert_eq!(g.label, vec![Some(0), Some(0), Some(0), Some(1)]);
    }
}
