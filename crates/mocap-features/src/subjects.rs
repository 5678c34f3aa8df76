//! Which points of one capture belong to which person, when a capture holds several.
//!
//! People in one capture volume stand apart: in the horizontal plane, the markers of one
//! subject lie within about half a metre of that subject's centre, and two subjects'
//! markers keep a gap between them. [`split_subjects`] clusters the visible markers of
//! every frame in the horizontal plane (k-means, started from the previous frame's
//! centres so that a subject keeps its cluster as it moves), and gives each point to the
//! subject it was clustered with in most of its frames. The vertical axis is the one
//! along which, when the capture moves, the lowest and highest markers stay at a constant
//! level over the trial (feet on a floor, heads at a height); else the one the trial's
//! `POINT:Y_SCREEN` names (most C3D writers give it; a display hint, wrong in some
//! files); else the
//! one whose removal leaves the tightest clusters (a standing body is tall, not wide).
//!
//! The number of subjects is given ([`SplitSettings::count`]) or found: `k` subjects are
//! found when, on frames spread over the trial, `k` clusters each hold at least
//! [`SplitSettings::min_markers`] visible markers and every two keep a horizontal gap of
//! at least [`SplitSettings::min_gap_m`] between their nearest markers (median over the
//! frames), and each spans at least [`SplitSettings::min_height_m`] vertically (an arm
//! held out is not a person). People who touch (a dance hold, a hand-off) are found as one subject: give the
//! count then.
//!
//! A cluster found that way with far fewer markers than the largest (fewer than
//! [`SplitSettings::min_share`] of its visible markers, median over the sampled frames)
//! is a bystander, not a subject: an experimenter or a passer-by wearing a few markers.
//! Its points are set apart ([`SubjectSplit::apart`]): they are not labelled, and they
//! are not among the subject's markers, whose body frame they would turn.

use mocap_io::Trial;

use crate::preprocess::unit_scale;

/// How [`split_subjects`] tells subjects apart. Distances in metres.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SplitSettings {
    /// Number of subjects in the capture; 0 = find it (1 to `max_subjects`).
    pub count: usize,
    /// The most subjects a search finds.
    pub max_subjects: usize,
    /// Least horizontal gap between the nearest markers of two subjects (median over the
    /// sampled frames) for the search to count them as two, metres.
    pub min_gap_m: f64,
    /// Least number of visible markers of each subject (median over the sampled frames)
    /// for the search to count it: a few markers on a prop or the floor are not a person.
    pub min_markers: usize,
    /// Least vertical extent of each subject's visible markers (median over the sampled
    /// frames) for the search to count it, metres: a standing person's markers span a
    /// metre or more (ankle to head, ankle to pelvis for a lower-body set), an arm held
    /// out from one person's body a few decimetres.
    pub min_height_m: f64,
    /// Frames the search samples, spread evenly over the trial.
    pub sample_frames: usize,
    /// Least share of the largest subject's visible markers (median over the sampled
    /// frames) a found subject must have to be labelled as one; a smaller one is a
    /// bystander, set apart. Not applied when the count is given.
    pub min_share: f64,
}

impl Default for SplitSettings {
    fn default() -> Self {
        SplitSettings {
            count: 0,
            max_subjects: 4,
            min_gap_m: 0.3,
            min_markers: 8,
            min_height_m: 0.6,
            sample_frames: 48,
            min_share: 0.5,
        }
    }
}

/// One subject of a capture.
#[derive(Debug, Clone, PartialEq)]
pub struct SubjectPoints {
    /// Its points (indices into the trial), ascending.
    pub points: Vec<usize>,
    /// Its name when the trial gives one: the label prefix most of its points carry
    /// (`Anna:LASI`), else the trial's `SUBJECTS:NAMES` in order; `None` otherwise.
    pub name: Option<String>,
}

/// The subjects of a capture, in the order of their first points.
#[derive(Debug, Clone, PartialEq)]
pub struct SubjectSplit {
    /// One entry per subject (one for a single-subject capture, holding every point given
    /// but those set apart).
    pub subjects: Vec<SubjectPoints>,
    /// The points of bystanders (see the module documentation), ascending: no subject's,
    /// left unlabelled. Empty in most captures.
    pub apart: Vec<usize>,
}

/// Splits the points `points` of `trial` (its markers: leave out model outputs) into the
/// capture's subjects (see the module documentation). With one subject, every point is
/// that subject's. Never fails: a trial with too few visible markers is one subject.
pub fn split_subjects(trial: &Trial, points: &[usize], settings: &SplitSettings) -> SubjectSplit {
    let one = || SubjectSplit {
        subjects: vec![SubjectPoints {
            points: points.to_vec(),
            name: None,
        }],
        apart: Vec::new(),
    };
    let cloud = Cloud::new(trial, points);
    let samples = cloud.sample_frames(settings.sample_frames.max(1));
    if samples.is_empty() {
        return one();
    }
    let k_max = settings.max_subjects.max(1);
    let k = match settings.count {
        0 => {
            let metres = unit_scale(&trial.units);
            let mut found = 1;
            for k in 2..=k_max {
                // The vertical is chosen per count: with too few clusters, the tightest
                // projection can be a side view that stacks heads over feet.
                let up = cloud.vertical(&samples, k, metres);
                if !cloud.separated(&samples, up, k, settings, metres) {
                    break;
                }
                found = k;
            }
            found
        }
        n => n,
    };
    if k <= 1 || points.len() < k {
        return one();
    }
    let up = cloud.vertical(&samples, k, unit_scale(&trial.units));
    let group = cloud.track(&samples, up, k);
    let mut subjects: Vec<SubjectPoints> = (0..k)
        .map(|_| SubjectPoints {
            points: Vec::new(),
            name: None,
        })
        .collect();
    for (i, &p) in points.iter().enumerate() {
        subjects[group[i]].points.push(p);
    }
    // Bystanders: found subjects with far fewer markers than the largest.
    let mut apart = Vec::new();
    if settings.count == 0 {
        let sizes = cloud.visible_per_group(&samples, &group, k);
        let largest = sizes.iter().copied().max().unwrap_or(0) as f64;
        for (g, s) in subjects.iter_mut().enumerate() {
            if (sizes[g] as f64) < settings.min_share * largest {
                apart.append(&mut s.points);
            }
        }
        apart.sort_unstable();
    }
    subjects.retain(|s| !s.points.is_empty());
    subjects.sort_by_key(|s| s.points[0]);
    name_subjects(trial, &mut subjects);
    SubjectSplit { subjects, apart }
}

/// Names each subject by the label prefix most of its points carry, when every subject
/// gets a different one; else by `SUBJECTS:NAMES` in order when it names as many.
fn name_subjects(trial: &Trial, subjects: &mut [SubjectPoints]) {
    let prefix_of = |p: usize| -> Option<&str> {
        let l = trial.labels.get(p)?;
        if mocap_io::is_generic_label(l) {
            return None;
        }
        mocap_io::label_prefix(l)
    };
    let mut names: Vec<Option<String>> = Vec::with_capacity(subjects.len());
    for s in subjects.iter() {
        let mut counts: Vec<(&str, usize)> = Vec::new();
        for &p in &s.points {
            if let Some(n) = prefix_of(p) {
                match counts.iter_mut().find(|(m, _)| *m == n) {
                    Some(c) => c.1 += 1,
                    None => counts.push((n, 1)),
                }
            }
        }
        let best = counts
            .iter()
            .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(a.0)))
            .map(|(n, _)| n.to_string());
        names.push(best);
    }
    let distinct = names.iter().all(Option::is_some)
        && (0..names.len()).all(|i| (0..i).all(|j| names[i] != names[j]));
    if distinct {
        for (s, n) in subjects.iter_mut().zip(names) {
            s.name = n;
        }
        return;
    }
    let listed: Vec<String> = trial
        .parameters
        .strings("SUBJECTS", "NAMES")
        .into_iter()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect();
    if listed.len() == subjects.len() {
        for (s, n) in subjects.iter_mut().zip(listed) {
            s.name = Some(n);
        }
    }
}

/// The given points of a trial, read frame by frame.
struct Cloud<'a> {
    trial: &'a Trial,
    points: &'a [usize],
}

/// One frame's visible points: their index in `Cloud::points` and position.
type FramePoints = Vec<(usize, [f64; 3])>;

impl<'a> Cloud<'a> {
    fn new(trial: &'a Trial, points: &'a [usize]) -> Cloud<'a> {
        Cloud { trial, points }
    }

    /// The visible points of frame `f` into `out` (cleared first).
    fn frame(&self, f: usize, out: &mut FramePoints) {
        out.clear();
        for (i, &p) in self.points.iter().enumerate() {
            if let Some(v) = self.trial.point(f, p) {
                if v != [0.0; 3] {
                    out.push((i, [v[0] as f64, v[1] as f64, v[2] as f64]));
                }
            }
        }
    }

    /// Up to `n` frames spread evenly over the trial that show at least two points, with
    /// their points.
    fn sample_frames(&self, n: usize) -> Vec<(usize, FramePoints)> {
        let nf = self.trial.frames();
        let mut out = Vec::new();
        if nf == 0 {
            return out;
        }
        let n = n.min(nf);
        let mut seen = usize::MAX;
        for s in 0..n {
            let f = (s * nf + nf / 2) / n;
            if f == seen {
                continue;
            }
            seen = f;
            let mut pts = FramePoints::new();
            self.frame(f, &mut pts);
            if pts.len() >= 2 {
                out.push((f, pts));
            }
        }
        out
    }

    /// The vertical axis (see the module documentation): the floor and head levels when
    /// they decide, else `POINT:Y_SCREEN` (a display hint, wrong in some files), else
    /// [`Cloud::up_axis`] for `k` clusters.
    fn vertical(&self, samples: &[(usize, FramePoints)], k: usize, metres: f64) -> usize {
        if let Some(a) = self.level_axis(samples, metres) {
            return a;
        }
        let screen = self.trial.parameters.strings("POINT", "Y_SCREEN");
        match screen.first().map(|s| s.trim().to_ascii_uppercase()) {
            Some(s) if s.ends_with('X') => 0,
            Some(s) if s.ends_with('Y') => 1,
            Some(s) if s.ends_with('Z') => 2,
            _ => self.up_axis(samples, k),
        }
    }

    /// The axis along which the lowest and the highest visible marker keep their level
    /// over the sampled frames (standard deviations summed), when it is clear: the other
    /// two move by at least 0.2 m and four times as much. `None` for a still capture.
    fn level_axis(&self, samples: &[(usize, FramePoints)], metres: f64) -> Option<usize> {
        if samples.len() < 8 {
            return None;
        }
        let sd = |v: &[f64]| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
        };
        let mut spread = [0.0f64; 3];
        for (a, out) in spread.iter_mut().enumerate() {
            let (mut lo, mut hi) = (Vec::new(), Vec::new());
            for (_, pts) in samples {
                let (l, h) = pts
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                        (l.min(p.1[a]), h.max(p.1[a]))
                    });
                lo.push(l);
                hi.push(h);
            }
            *out = (sd(&lo) + sd(&hi)) * metres;
        }
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| spread[a].total_cmp(&spread[b]));
        let (best, next) = (spread[order[0]], spread[order[1]]);
        (next >= 0.2 && best * 4.0 <= next).then_some(order[0])
    }

    /// The vertical axis when nothing else tells: the one whose removal leaves the tightest `k` clusters over the
    /// sampled frames.
    fn up_axis(&self, samples: &[(usize, FramePoints)], k: usize) -> usize {
        let mut best = (2, f64::INFINITY);
        for up in [2, 1, 0] {
            let sse: f64 = samples
                .iter()
                .map(|(_, pts)| {
                    let (centres, _) = kmeans(pts, up, k, None, 12);
                    sse(pts, up, &centres)
                })
                .sum();
            if sse < best.1 {
                best = (up, sse);
            }
        }
        best.0
    }

    /// Whether `k` clusters of the sampled frames look like `k` people: each with at least
    /// `min_markers` visible markers and every two at least `min_gap_m` apart (medians
    /// over the frames). `metres` is metres per trial unit.
    fn separated(
        &self,
        samples: &[(usize, FramePoints)],
        up: usize,
        k: usize,
        settings: &SplitSettings,
        metres: f64,
    ) -> bool {
        let mut sizes: Vec<Vec<usize>> = vec![Vec::new(); k];
        let mut gaps: Vec<f64> = Vec::new();
        let mut min_gaps = Vec::with_capacity(samples.len());
        let mut min_heights = Vec::with_capacity(samples.len());
        for (_, pts) in samples {
            if pts.len() < k * settings.min_markers.max(1) {
                // Too few markers for k people: this frame counts against them.
                sizes.iter_mut().for_each(|s| s.push(0));
                min_gaps.push(0.0);
                min_heights.push(0.0);
                continue;
            }
            let (centres, member) = kmeans(pts, up, k, None, 12);
            let mut span = vec![(f64::INFINITY, f64::NEG_INFINITY); centres.len()];
            for (&g, (_, v)) in member.iter().zip(pts) {
                span[g] = (span[g].0.min(v[up]), span[g].1.max(v[up]));
            }
            let lowest = span
                .iter()
                .map(|&(lo, hi)| if hi >= lo { hi - lo } else { 0.0 })
                .fold(f64::INFINITY, f64::min);
            min_heights.push(lowest);
            let mut n = vec![0usize; centres.len()];
            for &g in &member {
                n[g] += 1;
            }
            let mut sorted = n.clone();
            sorted.sort_unstable();
            for (s, c) in sizes.iter_mut().zip(sorted) {
                s.push(c);
            }
            gaps.clear();
            for a in 0..centres.len() {
                for b in a + 1..centres.len() {
                    gaps.push(nearest_gap(pts, &member, up, a, b));
                }
            }
            min_gaps.push(gaps.iter().copied().fold(f64::INFINITY, f64::min));
        }
        let smallest = sizes.iter_mut().map(|s| median_usize(s)).min().unwrap_or(0);
        let gap = median_f64(&mut min_gaps) * metres;
        let height = median_f64(&mut min_heights) * metres;
        smallest >= settings.min_markers
            && gap.is_finite()
            && gap >= settings.min_gap_m
            && height >= settings.min_height_m
    }

    /// Per group of `group` (each point's group, `k` groups), the median over the sampled
    /// frames of its visible points.
    fn visible_per_group(
        &self,
        samples: &[(usize, FramePoints)],
        group: &[usize],
        k: usize,
    ) -> Vec<usize> {
        let mut counts: Vec<Vec<usize>> = vec![Vec::with_capacity(samples.len()); k];
        for (_, pts) in samples {
            let mut n = vec![0usize; k];
            for &(i, _) in pts {
                if let Some(&g) = group.get(i) {
                    n[g.min(k - 1)] += 1;
                }
            }
            for (c, v) in counts.iter_mut().zip(n) {
                c.push(v);
            }
        }
        counts.iter_mut().map(|c| median_usize(c)).collect()
    }

    /// Each point's subject: the cluster it falls in over most of its frames, clusters
    /// followed from the best-populated sampled frame forwards and backwards.
    fn track(&self, samples: &[(usize, FramePoints)], up: usize, k: usize) -> Vec<usize> {
        let np = self.points.len();
        let mut votes = vec![0u32; np * k];
        let Some((start, pts)) = samples
            .iter()
            .max_by_key(|(f, p)| (p.len(), usize::MAX - f))
        else {
            return vec![0; np];
        };
        let (centres, _) = kmeans(pts, up, k, None, 20);
        let nf = self.trial.frames();
        let mut buf = FramePoints::new();
        let mut member = Vec::new();
        for forward in [true, false] {
            let mut c = centres.clone();
            let frames: Box<dyn Iterator<Item = usize>> = if forward {
                Box::new(*start..nf)
            } else {
                Box::new((0..*start).rev())
            };
            for f in frames {
                self.frame(f, &mut buf);
                if buf.is_empty() {
                    continue;
                }
                lloyd(&buf, up, &mut c, &mut member, 3);
                for (&(i, _), &g) in buf.iter().zip(&member) {
                    votes[i * k + g] += 1;
                }
            }
        }
        (0..np)
            .map(|i| {
                let v = &votes[i * k..i * k + k];
                (0..k).max_by_key(|&g| (v[g], k - g)).unwrap_or(0)
            })
            .collect()
    }
}

/// The two horizontal coordinates of `v` with `up` vertical.
fn horizontal(v: &[f64; 3], up: usize) -> [f64; 2] {
    [v[(up + 1) % 3], v[(up + 2) % 3]]
}

fn dist2(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
}

/// k-means of the points' horizontal positions: centres started at `init` or, without
/// it, by farthest-point seeding; at most `iterations` Lloyd steps. Returns the centres
/// and each point's cluster.
fn kmeans(
    pts: &FramePoints,
    up: usize,
    k: usize,
    init: Option<&[[f64; 2]]>,
    iterations: usize,
) -> (Vec<[f64; 2]>, Vec<usize>) {
    let k = k.min(pts.len()).max(1);
    let mut centres: Vec<[f64; 2]> = match init {
        Some(c) => c.to_vec(),
        None => {
            let h: Vec<[f64; 2]> = pts.iter().map(|(_, v)| horizontal(v, up)).collect();
            let n = h.len() as f64;
            let mean = [
                h.iter().map(|p| p[0]).sum::<f64>() / n,
                h.iter().map(|p| p[1]).sum::<f64>() / n,
            ];
            let far = |from: &[[f64; 2]]| {
                let mut best = (0, -1.0);
                for (i, &p) in h.iter().enumerate() {
                    let d = from
                        .iter()
                        .map(|&c| dist2(p, c))
                        .fold(f64::INFINITY, f64::min);
                    if d > best.1 {
                        best = (i, d);
                    }
                }
                h[best.0]
            };
            let mut c = vec![far(&[mean])];
            while c.len() < k {
                let next = far(&c);
                c.push(next);
            }
            c
        }
    };
    let mut member = Vec::new();
    lloyd(pts, up, &mut centres, &mut member, iterations);
    (centres, member)
}

/// Lloyd steps: each point to its nearest centre, each centre to its points' mean (a
/// centre without points stays). `member` receives each point's cluster.
fn lloyd(
    pts: &FramePoints,
    up: usize,
    centres: &mut [[f64; 2]],
    member: &mut Vec<usize>,
    iterations: usize,
) {
    let k = centres.len();
    member.clear();
    member.resize(pts.len(), 0);
    let mut sum = vec![[0.0f64; 3]; k];
    for it in 0..iterations.max(1) {
        let mut changed = false;
        for (m, (_, v)) in member.iter_mut().zip(pts) {
            let h = horizontal(v, up);
            let mut best = (0, f64::INFINITY);
            for (g, &c) in centres.iter().enumerate() {
                let d = dist2(h, c);
                if d < best.1 {
                    best = (g, d);
                }
            }
            if *m != best.0 {
                changed = true;
            }
            *m = best.0;
        }
        if it > 0 && !changed {
            break;
        }
        sum.iter_mut().for_each(|s| *s = [0.0; 3]);
        for (&g, (_, v)) in member.iter().zip(pts) {
            let h = horizontal(v, up);
            sum[g][0] += h[0];
            sum[g][1] += h[1];
            sum[g][2] += 1.0;
        }
        for (c, s) in centres.iter_mut().zip(&sum) {
            if s[2] > 0.0 {
                *c = [s[0] / s[2], s[1] / s[2]];
            }
        }
    }
}

/// Sum of squared horizontal distances (`up` vertical) of the points to their nearest
/// centre.
fn sse(pts: &FramePoints, up: usize, centres: &[[f64; 2]]) -> f64 {
    pts.iter()
        .map(|(_, v)| {
            let h = horizontal(v, up);
            centres
                .iter()
                .map(|&c| dist2(h, c))
                .fold(f64::INFINITY, f64::min)
        })
        .sum()
}

/// The smallest horizontal distance between a point of cluster `a` and one of `b`.
fn nearest_gap(pts: &FramePoints, member: &[usize], up: usize, a: usize, b: usize) -> f64 {
    let mut best = f64::INFINITY;
    for (i, (_, u)) in pts.iter().enumerate() {
        if member[i] != a {
            continue;
        }
        for (j, (_, v)) in pts.iter().enumerate() {
            if member[j] == b {
                best = best.min(dist2(horizontal(u, up), horizontal(v, up)));
            }
        }
    }
    best.sqrt()
}

fn median_usize(v: &mut [usize]) -> usize {
    if v.is_empty() {
        return 0;
    }
    v.sort_unstable();
    v[v.len() / 2]
}

fn median_f64(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A trial of `subjects` "people" of 12 markers each (spread over a 0.4 m x 0.3 m box
    /// from 0.1 m to 1.64 m high, a column like a body's markers), walking along x side by side `spacing` mm apart along y, in mm, z up;
    /// the points interleaved (subject of point p = p % subjects).
    fn crowd(subjects: usize, spacing: f32, frames: usize) -> Trial {
        let n = 12 * subjects;
        let mut t = Trial::new(frames, n, 100.0);
        t.units = "mm".into();
        for p in 0..n {
            let (s, m) = (p % subjects, p / subjects);
            let off = [
                ((m % 3) as f32 - 1.0) * 200.0,
                ((m / 3 % 2) as f32 - 0.5) * 300.0,
                100.0 + m as f32 * 140.0,
            ];
            for f in 0..frames {
                let x = f as f32 * 12.0 * if s % 2 == 0 { 1.0 } else { -0.6 };
                t.set_point(
                    f,
                    p,
                    Some([x + off[0], s as f32 * spacing + off[1], off[2]]),
                );
            }
            t.labels[p] = format!("*{p}");
        }
        t.parameters.set(
            "POINT",
            mocap_io::params::Parameter::strings("Y_SCREEN", &["+Z".into()]),
        );
        t
    }

    fn all(t: &Trial) -> Vec<usize> {
        (0..t.n_points()).collect()
    }

    #[test]
    fn two_people_two_metres_apart_are_found_and_split() {
        let t = crowd(2, 2000.0, 300);
        let s = split_subjects(&t, &all(&t), &SplitSettings::default());
        assert_eq!(s.subjects.len(), 2);
        for (k, sub) in s.subjects.iter().enumerate() {
            assert!(sub.points.iter().all(|p| p % 2 == k), "{:?}", sub.points);
            assert_eq!(sub.points.len(), 12);
            assert_eq!(sub.name, None);
        }
    }

    #[test]
    fn a_bystander_with_far_fewer_markers_is_set_apart() {
        // A subject of 24 markers (a crowd person's 12 and the same 80 mm beside them)
        // and a person of 9 markers 2.5 m away: 9 < 0.5 x 24.
        let body = crowd(1, 0.0, 200);
        let other = crowd(1, 0.0, 200);
        let mut t = Trial::new(200, 24 + 9, 100.0);
        t.units = "mm".into();
        for p in 0..24 {
            for f in 0..200 {
                let v = body.point(f, p % 12).unwrap();
                let dy = if p < 12 { 0.0 } else { 80.0 };
                t.set_point(f, p, Some([v[0], v[1] + dy, v[2]]));
            }
        }
        for k in 0..9 {
            for f in 0..200 {
                let v = other.point(f, k).unwrap();
                t.set_point(f, 24 + k, Some([v[0], v[1] + 2500.0, v[2]]));
            }
        }
        t.parameters = body.parameters.clone();
        let s = split_subjects(&t, &all(&t), &SplitSettings::default());
        assert_eq!(s.subjects.len(), 1);
        assert_eq!(s.subjects[0].points, (0..24).collect::<Vec<_>>());
        assert_eq!(s.apart, (24..33).collect::<Vec<_>>());
        // Two people of like size stay two subjects, and a given count sets none apart.
        let two = crowd(2, 2000.0, 200);
        assert!(split_subjects(&two, &all(&two), &SplitSettings::default())
            .apart
            .is_empty());
        let given = SplitSettings {
            count: 2,
            ..SplitSettings::default()
        };
        let s = split_subjects(&t, &all(&t), &given);
        assert_eq!(s.subjects.len(), 2);
        assert!(s.apart.is_empty());
    }

    #[test]
    fn one_person_is_one_subject() {
        let t = crowd(1, 0.0, 300);
        let s = split_subjects(&t, &all(&t), &SplitSettings::default());
        assert_eq!(s.subjects.len(), 1);
        assert_eq!(s.subjects[0].points, all(&t));
    }

    #[test]
    fn three_people_are_found_and_a_given_count_is_kept() {
        let t = crowd(3, 1500.0, 200);
        let s = split_subjects(&t, &all(&t), &SplitSettings::default());
        assert_eq!(s.subjects.len(), 3);
        for (k, sub) in s.subjects.iter().enumerate() {
            assert!(sub.points.iter().all(|p| p % 3 == k));
        }
        // Two people who walk together 0.15 m apart (a hand hold) are one for the search,
        // two when the count says so.
        let mut t = crowd(2, 450.0, 200);
        for f in 0..t.frames() {
            for p in (1..t.n_points()).step_by(2) {
                let v = t.point(f, p).unwrap();
                t.set_point(f, p, Some([v[0] + f as f32 * 12.0 * 1.6, v[1], v[2]]));
            }
        }
        assert_eq!(
            split_subjects(&t, &all(&t), &SplitSettings::default())
                .subjects
                .len(),
            1
        );
        let given = SplitSettings {
            count: 2,
            ..SplitSettings::default()
        };
        let s = split_subjects(&t, &all(&t), &given);
        assert_eq!(s.subjects.len(), 2);
        assert!(s.subjects[0].points.iter().all(|p| p % 2 == 0));
    }

    #[test]
    fn metres_and_y_up_are_handled() {
        let mut t = crowd(2, 2000.0, 100);
        // Metres, y up: (x, y, z) -> (x, z, y) / 1000.
        for f in 0..t.frames() {
            for p in 0..t.n_points() {
                let v = t.point(f, p).unwrap();
                t.set_point(f, p, Some([v[0] / 1e3, v[2] / 1e3, v[1] / 1e3]));
            }
        }
        t.units = "m".into();
        // The people walk side by side along x: the floor and head levels do not tell y
        // from z. Without Y_SCREEN the tightest clusters tell; with it, as it says.
        t.parameters.remove("POINT", "Y_SCREEN");
        let s = split_subjects(&t, &all(&t), &SplitSettings::default());
        assert_eq!(s.subjects.len(), 2);
        t.parameters.set(
            "POINT",
            mocap_io::params::Parameter::strings("Y_SCREEN", &["+Y".into()]),
        );
        let s = split_subjects(&t, &all(&t), &SplitSettings::default());
        assert_eq!(s.subjects.len(), 2);
        assert!(s.subjects[1].points.iter().all(|p| p % 2 == 1));
    }

    #[test]
    fn names_come_from_label_prefixes_then_the_subjects_parameter() {
        let mut t = crowd(2, 2000.0, 100);
        for p in 0..t.n_points() {
            t.labels[p] = format!("{}:RFIN{p}", if p % 2 == 0 { "Anna" } else { "Ben" });
        }
        let s = split_subjects(&t, &all(&t), &SplitSettings::default());
        let names: Vec<_> = s.subjects.iter().map(|s| s.name.clone()).collect();
        assert_eq!(names, [Some("Anna".into()), Some("Ben".into())]);

        let mut t = crowd(2, 2000.0, 100);
        t.parameters.set(
            "SUBJECTS",
            mocap_io::params::Parameter::strings("NAMES", &["Cleo".into(), "Dan".into()]),
        );
        let s = split_subjects(&t, &all(&t), &SplitSettings::default());
        assert_eq!(s.subjects[1].name.as_deref(), Some("Dan"));
    }

    /// One person with an arm of 8 markers held out 0.5 m from the body at shoulder
    /// height (a static T-pose): the arm is not a second subject.
    #[test]
    fn an_arm_held_out_is_not_a_person() {
        let body = crowd(1, 0.0, 20);
        let mut t = Trial::new(20, 20, 100.0);
        t.units = "mm".into();
        for p in 0..12 {
            t.copy_point(p, &body, p);
        }
        for a in 0..8 {
            for f in 0..20 {
                let x = f as f32 * 12.0;
                t.set_point(
                    f,
                    12 + a,
                    Some([x, 700.0 + a as f32 * 60.0, 1400.0 + (a % 2) as f32 * 40.0]),
                );
            }
            t.labels[12 + a] = format!("*{}", 12 + a);
        }
        let s = split_subjects(&t, &all(&t), &SplitSettings::default());
        assert_eq!(s.subjects.len(), 1);
    }

    #[test]
    fn an_empty_trial_is_one_subject() {
        let t = Trial::new(0, 3, 100.0);
        let s = split_subjects(&t, &[0, 1, 2], &SplitSettings::default());
        assert_eq!(s.subjects.len(), 1);
    }
}
