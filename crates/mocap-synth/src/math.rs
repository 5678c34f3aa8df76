//! Small fixed-size 3D vector and rotation helpers (no allocation, `Copy` types).

/// A 3-vector.
pub type V3 = [f64; 3];
/// A row-major 3x3 matrix.
pub type M3 = [[f64; 3]; 3];

/// The identity matrix.
pub const IDENTITY: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// `a + b`.
#[inline]
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a - b`.
#[inline]
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a * s`.
#[inline]
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// Euclidean norm.
#[inline]
pub fn norm(a: V3) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// `a / |a|` (the zero vector stays zero).
#[inline]
pub fn normalize(a: V3) -> V3 {
    let n = norm(a);
    if n > 0.0 {
        scale(a, 1.0 / n)
    } else {
        a
    }
}

/// Cross product.
#[inline]
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `m * v`.
#[inline]
pub fn mul_v(m: &M3, v: V3) -> V3 {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

/// `a * b`.
#[inline]
pub fn mul_m(a: &M3, b: &M3) -> M3 {
    let mut r = [[0.0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    r
}

/// `(sin x, cos x)` within 4e-7 of the libm values (0.4 um at a 1 m lever arm, far below
/// any marker noise) and several times as fast (the body model needs some 40 per
/// posture): Cody-Waite reduction by pi/2, then Taylor polynomials of degree 7 and 8 on
/// [-pi/4, pi/4]. Non-finite input gives NaN.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    const PIO2_HI: f64 = std::f64::consts::FRAC_PI_2;
    const PIO2_LO: f64 = 6.123_233_995_736_766e-17;
    // Round to nearest by the 1.5 * 2^52 trick (no libm call; exact for |x| < 2^50).
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    let k = (x * std::f64::consts::FRAC_2_PI + MAGIC) - MAGIC;
    let r = (x - k * PIO2_HI) - k * PIO2_LO;
    let r2 = r * r;
    let s = r + r * r2 * (-1.0 / 6.0 + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5_040.0)));
    let c = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24.0 + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40_320.0))));
    if x.is_nan() || x.abs() >= 1e15 {
        return (f64::NAN, f64::NAN);
    }
    match (k as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// Rotation by `angle` (radians) about the unit `axis` (Rodrigues).
#[inline]
pub fn axis_angle(axis: V3, angle: f64) -> M3 {
    axis_angle_sc(axis, sin_cos(angle))
}

/// [`axis_angle`] from the angle's `(sin, cos)`.
#[inline]
pub fn axis_angle_sc(axis: V3, (s, c): (f64, f64)) -> M3 {
    let t = 1.0 - c;
    let [x, y, z] = axis;
    [
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
    ]
}

/// Rotation about the y axis (the vertical of OpenSim's frames).
#[inline]
pub fn rot_y(angle: f64) -> M3 {
    rot_y_sc(sin_cos(angle))
}

/// [`rot_y`] from the angle's `(sin, cos)`.
#[inline]
pub fn rot_y_sc((s, c): (f64, f64)) -> M3 {
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

/// [`sin_cos`] of every element, in float arithmetic only (quadrant logic included) so
/// that the loop vectorises; same accuracy (4e-7) for |x| < 1e4, NaN in gives NaN out.
pub fn sin_cos_all<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
    const PIO2_HI: f64 = std::f64::consts::FRAC_PI_2;
    const PIO2_LO: f64 = 6.123_233_995_736_766e-17;
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    // Round to nearest for |v| < 2^50.
    let round = |v: f64| (v + MAGIC) - MAGIC;
    let mut sn = [0.0; N];
    let mut cs = [0.0; N];
    for ((&x, so), co) in x.iter().zip(sn.iter_mut()).zip(cs.iter_mut()) {
        let k = round(x * std::f64::consts::FRAC_2_PI);
        let r = (x - k * PIO2_HI) - k * PIO2_LO;
        let r2 = r * r;
        let s = r + r * r2 * (-1.0 / 6.0 + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5_040.0)));
        let c = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24.0 + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40_320.0))));
        // Quadrant q = k mod 4 (0..3) and its bits, as floats: floor(v) = round(v - 0.375)
        // for v a multiple of 1/4, floor(v) = round(v - 0.25) for v a multiple of 1/2.
        let q = k - 4.0 * round(k * 0.25 - 0.375);
        let hi = round(q * 0.5 - 0.25); // q >= 2
        let odd = q - 2.0 * hi; // q odd: sin and cos trade places
        let v = round((q + 1.0) * 0.5 - 0.25); // 0, 1, 1, 2
        let c_neg = v - 2.0 * round(v * 0.5 - 0.25); // quadrants 1 and 2
        let a = s + odd * (c - s);
        let b = c + odd * (s - c);
        *so = a * (1.0 - 2.0 * hi);
        *co = b * (1.0 - 2.0 * c_neg);
    }
    (sn, cs)
}

/// The body-fixed Z-X-Y sequence `Rz(a) * Rx(b) * Ry(c)` used by OpenSim's gait models for
/// the pelvis, hip, lumbar and shoulder joints (axis signs folded into the angles).
#[inline]
pub fn zxy(a: f64, b: f64, c: f64) -> M3 {
    zxy_sc(sin_cos(a), sin_cos(b), sin_cos(c))
}

/// [`zxy`] from the angles' `(sin, cos)`.
#[inline]
pub fn zxy_sc((sa, ca): (f64, f64), (sb, cb): (f64, f64), (sc, cc): (f64, f64)) -> M3 {
    // Rz(a)*Rx(b)
    let rzx = [
        [ca, -sa * cb, sa * sb],
        [sa, ca * cb, -ca * sb],
        [0.0, sb, cb],
    ];
    // * Ry(c)
    [
        [
            rzx[0][0] * cc - rzx[0][2] * sc,
            rzx[0][1],
            rzx[0][0] * sc + rzx[0][2] * cc,
        ],
        [
            rzx[1][0] * cc - rzx[1][2] * sc,
            rzx[1][1],
            rzx[1][0] * sc + rzx[1][2] * cc,
        ],
        [
            rzx[2][0] * cc - rzx[2][2] * sc,
            rzx[2][1],
            rzx[2][0] * sc + rzx[2][2] * cc,
        ],
    ]
}

/// Dot product.
#[inline]
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_matches_libm() {
        let mut worst = 0.0f64;
        for i in -200_000..=200_000 {
            let x = i as f64 * 1.37e-3 + 1e-9 * (i % 7) as f64;
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst < 4e-7, "{worst}");
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
        let xs: [f64; 9] = [-7.0, -3.2, -1.0, -0.3, 0.0, 0.5, 2.0, 4.5, 100.25];
        let (sn, cs) = sin_cos_all(&xs);
        for i in 0..9 {
            assert!((sn[i] - xs[i].sin()).abs() < 4e-7 && (cs[i] - xs[i].cos()).abs() < 4e-7);
        }
        assert!(sin_cos_all(&[f64::NAN]).0[0].is_nan());
    }

    fn close(a: &M3, b: &M3) -> bool {
        (0..3).all(|i| (0..3).all(|j| (a[i][j] - b[i][j]).abs() < 1e-12))
    }

    #[test]
    fn zxy_matches_products() {
        let (a, b, c) = (0.3, -0.7, 1.1);
        let rz = axis_angle([0.0, 0.0, 1.0], a);
        let rx = axis_angle([1.0, 0.0, 0.0], b);
        let ry = axis_angle([0.0, 1.0, 0.0], c);
        assert!(close(&zxy(a, b, c), &mul_m(&mul_m(&rz, &rx), &ry)));
        assert!(close(&rot_y(c), &ry));
        let v = mul_v(&rz, [1.0, 0.0, 0.0]);
        assert!((v[1] - a.sin()).abs() < 4e-7);
    }
}
