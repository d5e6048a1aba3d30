//! The force laws, each equation in one place.
//!
//! Sign convention: a scalar normal force `f > 0` is repulsive. `R` is the surface
//! separation (centerline distance minus both rounded radii); `R < 0` is overlap.

use nalgebra::Vector2;

/// Relative tolerance of the LAMMPS 2025 pair style (`EPSILON`, multiplied by a rounded radius).
pub const EPS: f64 = 1e-3;

/// Number of effective contacts in the LAMMPS j_a scaling (`EFF_CONTACTS`).
pub const EFF_CONTACTS: f64 = 2.0;

/// LAMMPS 2025 "shift" normal law: returns `(f, e)`, the scalar force and its energy.
///
/// With s = k_na·r_c: overlap (R ≤ 0) f = −k_n·R − s, e = (½k_n·R + s)·R;
/// cohesive zone (0 < R ≤ r_c) f = k_na·R − s, e = (−½k_na·R + s)·R; beyond r_c nothing.
/// The force is continuous and attractive (−s) at touching; the energy jumps by ½·k_na·r_c²
/// at the cutoff, as in the 2025 binary.
#[inline]
pub fn shift_normal_law(r: f64, k_n: f64, k_na: f64, cutoff: f64) -> (f64, f64) {
    let s = k_na * cutoff;
    if r <= 0.0 {
        (-k_n * r - s, (0.5 * k_n * r + s) * r)
    } else if r <= cutoff {
        (k_na * r - s, (-0.5 * k_na * r + s) * r)
    } else {
        (0.0, 0.0)
    }
}

/// The normal law of Fraige et al. (Eq. 1) as the rewritten LAMMPS style and the corrected
/// law use it: returns `(f_e, f_c, e)`, the elastic (repulsive, ≥ 0) and cohesive (attractive,
/// ≤ 0) scalar forces at j_a = 1, and the energy.
///
/// f_e = −k_n·R for R < 0 (overlap); f_c = −k_na·(r_c − R) for R ≤ r_c, the overlap of the
/// cohesive zones, which keeps growing when the surfaces deform; e = ½k_n·R²·𝟙(R < 0) −
/// ½k_na·(r_c − R)², continuous and zero at r_c; nothing beyond r_c.
#[inline]
pub fn normal_force(r: f64, k_n: f64, k_na: f64, cutoff: f64) -> (f64, f64, f64) {
    if r > cutoff {
        return (0.0, 0.0, 0.0);
    }
    let gap = cutoff - r;
    let f_c = -k_na * gap;
    let mut e = -0.5 * k_na * gap * gap;
    let mut f_e = 0.0;
    if r < 0.0 {
        f_e = -k_n * r;
        e += 0.5 * k_n * r * r;
    }
    (f_e, f_c, e)
}

/// Normal and tangential parts of a relative velocity with respect to the direction `delta`.
///
/// Returns `(v_n, v_t)` with v_n = (v·δ)δ/|δ|². A zero `delta` has no normal: everything is
/// tangential (LAMMPS would produce NaN there).
#[inline]
pub fn split_velocity(v_rel: Vector2<f64>, delta: Vector2<f64>) -> (Vector2<f64>, Vector2<f64>) {
    let d2 = delta.norm_squared();
    if d2 > 0.0 {
        let v_n = delta * (v_rel.dot(&delta) / d2);
        (v_n, v_rel - v_n)
    } else {
        (Vector2::zeros(), v_rel)
    }
}

/// Viscous damping force on the first body: −c_n·v_n − c_t·v_t.
#[inline]
pub fn viscous_damping(
    v_n: Vector2<f64>,
    v_t: Vector2<f64>,
    c_n: f64,
    c_t: f64,
) -> (Vector2<f64>, Vector2<f64>) {
    (-c_n * v_n, -c_t * v_t)
}

/// LAMMPS 2025 contact-length scaling j_a = max(δ_a / (EFF_CONTACTS·delta_ua), 1).
#[inline]
pub fn contact_length_factor(delta_a: f64, delta_ua: f64) -> f64 {
    (delta_a / (EFF_CONTACTS * delta_ua)).max(1.0)
}

/// The unit vector of `delta` scaled by `f`, or zero for a zero-length `delta` (no direction).
#[inline]
pub fn along(delta: Vector2<f64>, len: f64, f: f64) -> Vector2<f64> {
    if len > 0.0 {
        delta * (f / len)
    } else {
        Vector2::zeros()
    }
}

/// z-component of the 2D cross product a × b (the torque of force b at lever a).
#[inline]
pub fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Velocity of a body point at lever `r` from the centre: v + ω × r.
#[inline]
pub fn point_velocity(v: Vector2<f64>, omega: f64, r: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(v.x - omega * r.y, v.y + omega * r.x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_force_is_continuous_with_consistent_energy() {
        let (k_n, k_na, rc) = (100.0, 2.0, 0.1);
        assert_eq!(normal_force(rc, k_n, k_na, rc).2, 0.0);
        let (fe, fc, e) = normal_force(0.0, k_n, k_na, rc);
        assert_eq!(fe, 0.0);
        assert!((fc + k_na * rc).abs() < 1e-15);
        assert!((e + 0.5 * k_na * rc * rc).abs() < 1e-15);
        for &r in &[-0.3, -0.01, 0.03, 0.09] {
            let h = 1e-6;
            let de = (normal_force(r + h, k_n, k_na, rc).2 - normal_force(r - h, k_n, k_na, rc).2)
                / (2.0 * h);
            let (fe, fc, _) = normal_force(r, k_n, k_na, rc);
            assert!((fe + fc + de).abs() < 1e-6, "r = {r}");
        }
    }

    #[test]
    fn shift_law_is_continuous_and_derivative_of_energy() {
        let (k_n, k_na, rc) = (100.0, 2.0, 0.1);
        let (f0, e0) = shift_normal_law(0.0, k_n, k_na, rc);
        assert_eq!(e0, 0.0);
        assert!((f0 + k_na * rc).abs() < 1e-15);
        let (fc, ec) = shift_normal_law(rc, k_n, k_na, rc);
        assert!(fc.abs() < 1e-15);
        assert!((ec - 0.5 * k_na * rc * rc).abs() < 1e-15);
        assert_eq!(shift_normal_law(rc * 1.0001, k_n, k_na, rc), (0.0, 0.0));
        for &r in &[-0.05, -0.01, 0.02, 0.07] {
            let h = 1e-6;
            let de = (shift_normal_law(r + h, k_n, k_na, rc).1
                - shift_normal_law(r - h, k_n, k_na, rc).1)
                / (2.0 * h);
            assert!((shift_normal_law(r, k_n, k_na, rc).0 + de).abs() < 1e-6);
        }
    }
}
