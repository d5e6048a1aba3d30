//! Runs the physical validation scenarios of the corrected Fraige law and writes their
//! numbers and time series to `docs/validation/validation.json`; `tools/plot_validation.py`
//! turns that into the PNG plots linked from the README.
//!
//! `cargo run --release --example validation && python3 tools/plot_validation.py`

#[path = "../tests/common/validation.rs"]
mod validation;
use serde_json::json;
use validation::Slider;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let disks: Vec<_> = [1.0, 2.0, 5.0, 10.0, 20.0, 30.0, 50.0, 80.0]
        .iter()
        .map(|&c| validation::disk_impact(c))
        .collect();
    let squares: Vec<_> = [2.0, 10.0, 30.0]
        .iter()
        .map(|&c| validation::square_impact(c))
        .collect();
    let rest = validation::cohesive_rest();
    let mu: f64 = 0.5;
    let hold = validation::incline((0.8 * mu).atan(), mu, true, Slider::Square, 40_000);
    let slide = validation::incline((1.6 * mu).atan(), mu, true, Slider::Square, 40_000);
    let creep = validation::incline((0.8 * mu).atan(), mu, false, Slider::Square, 40_000);
    let roll = validation::incline(0.3, 0.8, true, Slider::Disk, 40_000);
    let audit = validation::energy_audit_squares(5e-5, 100_000);
    let audit_half = validation::energy_audit_squares(2.5e-5, 200_000);
    for d in &disks {
        println!(
            "disk impact c_n {:>5}: e {:.5} (closed form {:.5}), t_c {:.6} ({:.6})",
            d.c_n,
            d.restitution,
            d.restitution_closed_form,
            d.contact_time,
            d.contact_time_closed_form
        );
    }
    println!(
        "rest separation {:.6e} (closed form {:.6e})",
        rest.separation, rest.separation_closed_form
    );
    println!(
        "incline: hold a = {:.2e}; slide a = {:.5} (closed form {:.5}); creep v = {:.5} (c_t limit {:.5}); rolling a = {:.5} ({:.5})",
        hold.acceleration,
        slide.acceleration,
        validation::G * (slide.theta.sin() - mu * slide.theta.cos()),
        creep.speed,
        validation::G * creep.theta.sin() / 50.0,
        roll.acceleration,
        2.0 / 3.0 * validation::G * 0.3f64.sin()
    );
    println!(
        "energy audit: drift {:.2e}, amplitude {:.2e} (dt/2: {:.2e}, ratio {:.2})",
        audit.drift,
        audit.amplitude,
        audit_half.amplitude,
        audit.amplitude / audit_half.amplitude
    );
    let out = json!({
        "disk_impacts": disks, "square_impacts": squares, "cohesive_rest": rest,
        "incline": {"hold": hold, "slide": slide, "creep": creep, "roll": roll, "g": validation::G},
        "energy_audit": [audit, audit_half],
    });
    std::fs::create_dir_all("docs/validation")?;
    std::fs::write(
        "docs/validation/validation.json",
        serde_json::to_string(&out)?,
    )?;
    println!("wrote docs/validation/validation.json");
    Ok(())
}
