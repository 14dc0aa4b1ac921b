#![allow(missing_docs)]
use ttwr_loop::*;
fn main() {
    for (ts_ms, sub) in [(33u32, 33u32), (10, 10), (5, 5), (2, 2), (1, 1)] {
        let mut s = Scenario::<f64>::paper_ideal();
        s.period_s = ts_ms as f64 * 1e-3;
        s.substeps = sub;
        s.control_steps = (3000 / ts_ms) as u32;
        match run(&s) {
            Ok(f) => println!("Ts={ts_ms}ms ok: e_pos={:.5} gamma={:?} tau={:?}", f.position_error_m, f.gamma_hat.as_slice(), f.tau.as_slice()),
            Err(e) => println!("Ts={ts_ms}ms: {e}"),
        }
    }
}
