//! Prints what the C3D reader makes of each file given: counts, rates, warnings, and the
//! first valid sample of the first point.
//!
//! `cargo run -p mocap-io --example c3d_info -- FILE.c3d...`

fn main() {
    for path in std::env::args().skip(1) {
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) => {
                println!("{path}: {e}");
                continue;
            }
        };
        match mocap_io::c3d::read(&bytes) {
            Err(e) => println!("{path}: ERROR {e}"),
            Ok(t) => {
                println!(
                    "{path}: {} points x {} frames @ {} Hz (first {}), analog {} x {} @ {} Hz, {} events",
                    t.n_points(),
                    t.frames(),
                    t.rate,
                    t.first_frame,
                    t.analog.channels(),
                    t.analog.samples(),
                    t.analog.rate,
                    t.events.len()
                );
                if let mocap_io::FormatExtra::C3d(i) = &t.extra {
                    println!(
                        "  {} {:?} scale {} data_start {} claimed {} coded gaps {}",
                        i.processor.name(),
                        i.storage,
                        i.point_scale,
                        i.data_start,
                        i.frames_claimed,
                        i.coded_gaps
                    );
                    for w in &i.warnings {
                        println!("  warning: {w}");
                    }
                }
                let first = (0..t.frames())
                    .flat_map(|f| (0..t.n_points()).map(move |p| (f, p)))
                    .find_map(|(f, p)| t.point(f, p).map(|v| (f, p, v, t.residuals[[f, p]])));
                println!("  first sample: {first:?}");
                if t.analog.channels() > 0 {
                    println!(
                        "  analog row 0: {:?}",
                        t.analog.data.row(0).iter().take(6).collect::<Vec<_>>()
                    );
                }
                for e in t.events.iter().take(3) {
                    println!("  event {:?}", e);
                }
            }
        }
    }
}
