//! The units of gelcad's observables, for tables, axes and pages.

/// The unit of observable `name` ("" for counts and pure numbers).
pub fn unit_of(name: &str) -> &'static str {
    match name {
        "tip_angle" | "wrap_angle" | "ray_tip_angle" => "rad",
        "current_density" => "mA/mm²",
        "charge_drawn" => "mC",
        n if n.starts_with("curvature") => "1/mm",
        n if n.starts_with("tip_") || n.starts_with("center_") || n == "end_to_end" => "mm",
        n if n.ends_with("_time") || n.starts_with("time_") => "s",
        _ => "",
    }
}

/// `name [unit]`, or the name alone for a pure number.
pub fn with_unit(name: &str) -> String {
    match unit_of(name) {
        "" => name.to_string(),
        u => format!("{name} [{u}]"),
    }
}
