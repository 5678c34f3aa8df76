//! Which of a model's labels a trial may take: the labels the caller allows
//! ([`crate::Labeler::with_labels`], `label --markers`) and the body regions the trial
//! wears (docs/ALGORITHM.md, stage 17).
//!
//! A model's labels are grouped by body region: head, trunk, each arm, pelvis, each leg
//! (the regions of the built-in landmarks, [`mocap_synth::landmarks::landmark`]; a label
//! without a built-in landmark belongs to no region and is never taken away). After the
//! assignment, the head or an arm, when it has at least two labels and fewer than
//! [`crate::settings::RegionSettings::min_share`] of them were given, is taken to be
//! absent (a lower-body protocol has no head band and no arm markers; the few pieces that
//! took those labels are markers outside the set or mislabelled leg markers): its labels
//! are taken away and the assignment runs again without them. The trunk, the pelvis and
//! the legs are never taken away: lower-body protocols often keep one or two trunk
//! markers (C7, CLAV) for the trunk's angles, and a lower-body set is what the others
//! are measured on.

use mocap_synth::landmarks::{landmark, Region};

use crate::assign::Assignment;

/// The labels of a model on one body region.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BodyRegion {
    /// The region's name in reports (`left arm`, `head`, ...).
    pub name: &'static str,
    /// The model's classes on it.
    pub classes: Vec<usize>,
    /// Whether the region may be found absent (the head and the arms).
    pub removable: bool,
}

/// The body regions' names, in the order [`body_regions`] gives them.
pub(crate) const NAMES: [&str; 7] = [
    "head",
    "trunk",
    "left arm",
    "right arm",
    "pelvis",
    "left leg",
    "right leg",
];

/// The body regions of `labels` (the model's marker labels in class order), in the order
/// head, trunk, left arm, right arm, pelvis, left leg, right leg; regions none of the
/// labels is on are left out.
pub(crate) fn body_regions(labels: &[String]) -> Vec<BodyRegion> {
    let mut groups: Vec<Vec<usize>> = vec![Vec::new(); NAMES.len()];
    for (c, label) in labels.iter().enumerate() {
        let bare = mocap_io::bare_label(label);
        let Some(lm) = landmark(bare) else { continue };
        let left = bare
            .as_bytes()
            .first()
            .is_some_and(|b| b.eq_ignore_ascii_case(&b'L'));
        let g = match lm.region {
            Region::Head => 0,
            Region::Trunk => 1,
            Region::Arm if left => 2,
            Region::Arm => 3,
            Region::Pelvis => 4,
            Region::Thigh | Region::Shank | Region::Foot if left => 5,
            Region::Thigh | Region::Shank | Region::Foot => 6,
        };
        groups[g].push(c);
    }
    NAMES
        .iter()
        .zip(groups)
        .filter(|(_, g)| !g.is_empty())
        .map(|(&name, classes)| BodyRegion {
            name,
            removable: matches!(name, "head" | "left arm" | "right arm"),
            classes,
        })
        .collect()
}

/// Per class of `n_labels`, whether `assignment` gives it to a piece.
pub(crate) fn given_labels(assignment: &Assignment, n_labels: usize) -> Vec<bool> {
    let mut given = vec![false; n_labels];
    for l in assignment.label.iter().flatten() {
        if let Some(g) = given.get_mut(*l) {
            *g = true;
        }
    }
    given
}

/// The regions of `regions` a trial lacks when `given` (per class, [`given_labels`]) are
/// the labels its assignment gave: the removable ones of at least two labels of which
/// fewer than `min_share` were given. When no label was given, none is absent.
pub(crate) fn absent_regions<'r>(
    regions: &'r [BodyRegion],
    given: &[bool],
    min_share: f64,
) -> Vec<&'r BodyRegion> {
    if given.iter().all(|g| !g) {
        return Vec::new();
    }
    regions
        .iter()
        .filter(|r| {
            let n = r.classes.iter().filter(|&&c| given[c]).count();
            r.removable && r.classes.len() >= 2 && (n as f64) < min_share * r.classes.len() as f64
        })
        .collect()
}

/// Moves the probability of every class `allowed` refuses to the unlabelled class (index
/// `allowed.len()`, when `rows` have it), in every row of `rows` (`classes` wide): a label
/// the trial may not take is evidence that the piece is none of the others.
pub(crate) fn mask_rows(rows: &mut [f32], classes: usize, allowed: &[bool]) {
    let unlabelled = (classes > allowed.len()).then_some(allowed.len());
    for row in rows.chunks_exact_mut(classes) {
        let mut moved = 0f32;
        for (p, &ok) in row.iter_mut().zip(allowed) {
            if !ok {
                moved += *p;
                *p = 0.0;
            }
        }
        if let Some(u) = unlabelled {
            row[u] += moved;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn plug_in_gait_regions() {
        let set = mocap_io::markerset::MarkerSet::builtin("plug-in-gait").unwrap();
        let l: Vec<String> = set.labels().iter().map(|s| s.to_string()).collect();
        let r = body_regions(&l);
        let names: Vec<&str> = r.iter().map(|r| r.name).collect();
        assert_eq!(names, NAMES);
        let count: Vec<usize> = r.iter().map(|r| r.classes.len()).collect();
        // The shoulders (acromion) are on the trunk.
        assert_eq!(count, [4, 7, 6, 6, 4, 6, 6]);
        let of = |n: &str| r.iter().find(|r| r.name == n).unwrap();
        let idx = |x: &str| l.iter().position(|y| y == x).unwrap();
        assert!(of("left leg").classes.contains(&idx("LHEE")));
        assert!(of("right arm").classes.contains(&idx("RFIN")));
        assert!(of("trunk").classes.contains(&idx("RBAK")));
    }

    #[test]
    fn unknown_labels_have_no_region() {
        let r = body_regions(&labels("FOO BAR LASI"));
        assert_eq!(r.len(), 1);
        assert_eq!(r[0].classes, vec![2]);
    }

    #[test]
    fn a_region_given_too_few_labels_is_absent() {
        let l = labels("LFHD RFHD LBHD RBHD LASI RASI LPSI RPSI C7 T10 CLAV");
        let r = body_regions(&l);
        // One head label of four, every pelvis label, one trunk label of three.
        let mut a = Assignment {
            label: vec![Some(0), Some(4), Some(5), Some(6), Some(7), Some(8), None],
            ..Default::default()
        };
        let absent = absent_regions(&r, &given_labels(&a, l.len()), 0.5);
        assert_eq!(absent.len(), 1, "the trunk is never absent");
        assert_eq!(absent[0].name, "head");
        // Two of four is half: present.
        a.label.push(Some(1));
        assert!(absent_regions(&r, &given_labels(&a, l.len()), 0.5).is_empty());
        // Nothing given: no region is absent.
        a.label = vec![None];
        assert!(absent_regions(&r, &given_labels(&a, l.len()), 0.5).is_empty());
    }

    #[test]
    fn masked_mass_goes_to_unlabelled() {
        let mut rows = vec![0.5, 0.3, 0.2, 0.0, 0.1, 0.9];
        mask_rows(&mut rows, 3, &[true, false]);
        assert_eq!(rows, vec![0.5, 0.0, 0.5, 0.0, 0.0, 1.0]);
        let mut no_unl = vec![0.4, 0.6];
        mask_rows(&mut no_unl, 2, &[false, true]);
        assert_eq!(no_unl, vec![0.0, 0.6]);
    }
}
