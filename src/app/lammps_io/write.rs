//! `write_data`: a [`LammpsData`] as a data file LAMMPS 22 Jul 2025 reads back value for value
//! (shortest round-trip numbers; sections Atoms, Bodies, Velocities in that order).

use std::fmt::Write as _;

use super::data::LammpsData;

/// A float as the shortest text that parses back to the same bits, in a syntax LAMMPS accepts
/// (plain for moderate magnitudes, `1.5e-7` style otherwise).
fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-5..1e16).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The data file text of `data` (its warnings are not written).
pub fn write_data(data: &LammpsData) -> String {
    let h = &data.header;
    let b = &h.bounds;
    let mut s = String::new();
    let title = data.title.replace(['\n', '\r'], " ");
    let _ = writeln!(s, "{title}\n");
    let _ = writeln!(s, "{} atoms", data.atoms.len());
    let _ = writeln!(s, "{} bodies", data.atoms.len());
    let _ = writeln!(s, "{} atom types\n", h.atom_types);
    for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
        let _ = writeln!(s, "{} {} {axis}lo {axis}hi", num(b.lo[k]), num(b.hi[k]));
    }
    s.push_str("\nAtoms # body\n\n");
    for a in &data.atoms {
        let _ = write!(
            s,
            "{} {} 1 {} {} {} {}",
            a.id,
            a.atom_type,
            num(a.mass),
            num(a.position[0]),
            num(a.position[1]),
            num(a.position[2])
        );
        if data.image_flags {
            let _ = write!(s, " {} {} {}", a.image[0], a.image[1], a.image[2]);
        }
        s.push('\n');
    }
    s.push_str("\nBodies\n\n");
    for a in &data.atoms {
        let body = &a.body;
        let n = body.vertices.len();
        let i = &body.inertia;
        let _ = writeln!(s, "{} 1 {}\n{n}", a.id, 6 + 3 * n + 1);
        let _ = writeln!(
            s,
            "{} {} {} {} {} {}",
            num(i.ixx),
            num(i.iyy),
            num(i.izz),
            num(i.ixy),
            num(i.ixz),
            num(i.iyz)
        );
        for v in &body.vertices {
            let _ = writeln!(s, "{} {} {}", num(v[0]), num(v[1]), num(v[2]));
        }
        let _ = writeln!(s, "{}", num(body.diameter));
    }
    if data.velocities {
        s.push_str("\nVelocities\n\n");
        for a in &data.atoms {
            let (v, l) = (&a.velocity, &a.angmom);
            let _ = writeln!(
                s,
                "{} {} {} {} {} {} {}",
                a.id,
                num(v[0]),
                num(v[1]),
                num(v[2]),
                num(l[0]),
                num(l[1]),
                num(l[2])
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::num;
    use crate::app::lammps_io::numbers::parse_float;

    #[test]
    fn numbers_round_trip_in_lammps_syntax() {
        for x in [
            0.0,
            -0.0,
            1.0,
            0.1,
            1.0 / 3.0,
            1e-5,
            9.99e-6,
            1e16,
            1.5e300,
            5e-324,
            -2.5e-7,
            f64::MAX,
            123456.789,
        ] {
            let s = num(x);
            assert_eq!(
                parse_float(&s).map(f64::to_bits),
                Some(x.to_bits()),
                "{x:e} -> {s}"
            );
        }
    }
}
