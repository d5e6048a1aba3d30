//! Runs the physical validation scenarios of the corrected Fraige law and writes their
//! numbers and time series to `docs/validation/validation.json`; `tools/plot_validation.py`
//! turns that into the PNG plots linked from the README.
//!
//! `cargo run --release --example validation && python3 tools/plot_validation.py`

#[path = "../tests/common/validation.rs"]
mod validation;
use serde_json::json;
use validation::{PileConfig, Slider, G};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut impacts: Vec<_> = [1.0, 2.0, 5.0, 10.0, 20.0, 30.0, 50.0, 80.0]
        .iter()
        .map(|&c| validation::disk_impact(c, 0.0, 1e-5))
        .collect();
    impacts.extend(
        [2.0, 10.0, 30.0]
            .iter()
            .map(|&c| validation::square_impact(c, 0.0, 1e-5)),
    );
    impacts.push(validation::disk_impact(30.0, 0.01, 1e-5));
    impacts.push(validation::square_impact(30.0, 0.01, 1e-5));
    for d in &impacts {
        println!(
            "{} c_n {:>4} r_c {:>4}: e {:.5} (closed form {:.5}), t_c {:.6} ({:.6})",
            d.case,
            d.c_n,
            d.cutoff,
            d.restitution,
            d.restitution_closed_form,
            d.contact_time,
            d.contact_time_closed_form
        );
    }
    let rest = [
        validation::cohesive_rest(false),
        validation::cohesive_rest(true),
    ];
    for r in &rest {
        println!(
            "{} rest separation {:.9e} (closed form {:.9e})",
            r.case, r.separation, r.separation_closed_form
        );
    }
    let mut capture = vec![];
    for squares in [false, true] {
        for f in [0.99, 1.01, 1.1] {
            let c = validation::cohesive_capture(squares, f);
            println!(
                "{} capture at {f} v_escape ({:.5}): bound {}, final speed {:.8} (closed form {:.8})",
                c.case, c.v_escape, c.bound, c.final_speed, c.final_speed_closed_form
            );
            capture.push(c);
        }
    }
    let mu: f64 = 0.5;
    let hold = validation::incline(
        (0.8 * mu).atan(),
        mu,
        50.0,
        true,
        Slider::Square,
        40_000,
        20_000,
    );
    let slide = validation::incline(
        (1.6 * mu).atan(),
        mu,
        1.0,
        true,
        Slider::Square,
        40_000,
        10_000,
    );
    let creep = validation::incline(
        (0.8 * mu).atan(),
        mu,
        50.0,
        false,
        Slider::Square,
        40_000,
        20_000,
    );
    let roll = validation::incline(0.3, 0.8, 50.0, true, Slider::Disk, 40_000, 10_000);
    let k = slide.series.len() / 2;
    let (v, a) = validation::acceleration_at(&slide, k, 2);
    let lever = 0.5 + 0.5 * roll.separation;
    println!(
        "incline: hold: displacement after settling {:.2e}; slide at v = {v:.5}: a = {a:.6} (closed \
         form {:.6}); creep v = {:.8} ({:.8}); rolling a = {:.9} ({:.9})",
        hold.creep,
        validation::sliding_acceleration(&slide, v),
        creep.speed,
        validation::creep_speed(&creep),
        roll.acceleration,
        validation::rolling_acceleration(roll.theta, lever)
    );
    let audits = [
        validation::energy_audit_squares(5e-5, 100_000, false),
        validation::energy_audit_squares(2.5e-5, 200_000, false),
        validation::energy_audit_squares(5e-5, 100_000, true),
        validation::energy_audit_squares(2.5e-5, 200_000, true),
        validation::energy_audit_disks(5e-5, 100_000),
        validation::energy_audit_disks(2.5e-5, 200_000),
    ];
    for w in audits.chunks(2) {
        let (a, b) = (&w[0], &w[1]);
        println!(
            "energy audit, {}: drift {:.2e} (dt/2: {:.2e}), amplitude {:.2e} (dt/2: {:.2e}, ratio \
             {:.3})",
            a.case,
            a.drift,
            b.drift,
            a.amplitude,
            b.amplitude,
            a.amplitude / b.amplitude
        );
    }
    let pile = validation::pile_audit(PileConfig::default_pile());
    print!("{}", validation::pile_report(&pile));
    let out = json!({
        "impacts": impacts, "cohesive_rest": rest, "capture": capture,
        "incline": {"hold": hold, "slide": slide, "creep": creep, "roll": roll, "g": G,
                    "roll_lever": lever},
        "energy_audit": audits, "pile": pile,
    });
    std::fs::create_dir_all("docs/validation")?;
    std::fs::write(
        "docs/validation/validation.json",
        serde_json::to_string(&out)?,
    )?;
    println!("wrote docs/validation/validation.json");
    Ok(())
}
