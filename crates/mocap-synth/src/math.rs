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

/// Rotation by `angle` (radians) about the unit `axis` (Rodrigues).
#[inline]
pub fn axis_angle(axis: V3, angle: f64) -> M3 {
    let (s, c) = angle.sin_cos();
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
    let (s, c) = angle.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

/// The body-fixed Z-X-Y sequence `Rz(a) * Rx(b) * Ry(c)` used by OpenSim's gait models for
/// the pelvis, hip, lumbar and shoulder joints (axis signs folded into the angles).
#[inline]
pub fn zxy(a: f64, b: f64, c: f64) -> M3 {
    let (sa, ca) = a.sin_cos();
    let (sb, cb) = b.sin_cos();
    let (sc, cc) = c.sin_cos();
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
        assert!((v[1] - a.sin()).abs() < 1e-12);
    }
}
