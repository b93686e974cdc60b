//! Descriptor matching: nearest neighbour by Hamming distance with Lowe's ratio test and a
//! mutual check, over all pairs or only pairs close to where a prior map puts them.

use crate::features::Features;

/// How matches are accepted.
#[derive(Debug, Clone, Copy)]
pub struct MatchParams {
    /// Largest Hamming distance of an accepted match (of 256 bits).
    pub max_distance: u32,
    /// The best candidate must beat the second best by this factor.
    pub ratio: f32,
}

impl Default for MatchParams {
    fn default() -> Self {
        Self {
            max_distance: 64,
            ratio: 0.85,
        }
    }
}

fn hamming(a: &[u128; 2], b: &[u128; 2]) -> u32 {
    (a[0] ^ b[0]).count_ones() + (a[1] ^ b[1]).count_ones()
}

/// Matches `(index in a, index in b)`. With `radius`, only pairs whose positions lie within
/// `radius` pixels of each other are considered (both sets in the same coordinates).
pub fn match_features(
    a: &Features,
    b: &Features,
    radius: Option<f64>,
    p: &MatchParams,
) -> Vec<(usize, usize)> {
    let near = |i: usize, j: usize| match radius {
        Some(r) => {
            let (pa, pb) = (a.points[i], b.points[j]);
            (pa.0 - pb.0).abs() <= r && (pa.1 - pb.1).abs() <= r
        }
        None => true,
    };
    // Best in b for every a, and best in a for every b (for the mutual check).
    let mut best_b = vec![(u32::MAX, u32::MAX, usize::MAX); a.len()];
    let mut best_a = vec![(u32::MAX, usize::MAX); b.len()];
    for (i, da) in a.descriptors.iter().enumerate() {
        for (j, db) in b.descriptors.iter().enumerate() {
            if !near(i, j) {
                continue;
            }
            let d = hamming(da, db);
            let e = &mut best_b[i];
            if d < e.0 {
                *e = (d, e.0, j);
            } else if d < e.1 {
                e.1 = d;
            }
            if d < best_a[j].0 {
                best_a[j] = (d, i);
            }
        }
    }
    best_b
        .iter()
        .enumerate()
        .filter_map(|(i, &(d, second, j))| {
            let ok = j != usize::MAX
                && d <= p.max_distance
                && (second == u32::MAX || (d as f32) < p.ratio * second as f32)
                && best_a[j].1 == i;
            ok.then_some((i, j))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn feats(points: &[(f64, f64)], descs: &[[u128; 2]]) -> Features {
        Features {
            points: points.to_vec(),
            descriptors: descs.to_vec(),
        }
    }

    #[test]
    fn nearest_mutual_ratio_and_radius() {
        let d0 = [0u128, 0];
        let d1 = [u128::MAX, 0];
        let d2 = [0xFFFF_FFFFu128, 0];
        let a = feats(&[(10.0, 10.0), (50.0, 50.0)], &[d0, d1]);
        // b: a close copy of d0 (3 bits), an exact d1 far away, d2 (32 bits from d0).
        let b = feats(
            &[(12.0, 10.0), (300.0, 50.0), (11.0, 11.0)],
            &[[0b111, 0], d1, d2],
        );
        let p = MatchParams::default();
        assert_eq!(match_features(&a, &b, None, &p), vec![(0, 0), (1, 1)]);
        // Within 20 px, d1 has no candidate at all.
        assert_eq!(match_features(&a, &b, Some(20.0), &p), vec![(0, 0)]);
        // A strict ratio rejects the d0 match (3 vs 32 passes at 0.85, fails at 0.05).
        let strict = MatchParams { ratio: 0.05, ..p };
        assert_eq!(match_features(&a, &b, Some(20.0), &strict), vec![]);
    }
}
