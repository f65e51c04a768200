//! The smoothing differentiator of the data preparation: exact on
//! polynomials of its order (ends included), zero phase, and its noise
//! gain on white noise as the least-squares theory predicts.

use identify::smooth::savitzky_golay;

#[test]
fn cubic_is_reproduced_with_its_derivatives_everywhere() {
    let dt = 0.01;
    let f = |t: f64| 2.0 - 3.0 * t + 0.5 * t * t + 4.0 * t * t * t;
    let x: Vec<f64> = (0..200).map(|i| f(i as f64 * dt)).collect();
    let s = savitzky_golay(&x, dt, 12, 3);
    for i in 0..200 {
        let t = i as f64 * dt;
        assert!((s.value[i] - f(t)).abs() < 1e-9, "value at {i}");
        assert!(
            (s.d1[i] - (-3.0 + t + 12.0 * t * t)).abs() < 1e-7,
            "d1 at {i}"
        );
        assert!((s.d2[i] - (1.0 + 24.0 * t)).abs() < 1e-5, "d2 at {i}");
    }
}

#[test]
fn sine_keeps_its_phase_and_noise_is_attenuated() {
    let dt = 0.01;
    let w = 2.0 * std::f64::consts::PI * 0.5; // 0.5 Hz, a corner-to-corner time scale
    // Deterministic pseudo-noise, +-0.01 uniform (sd 0.0058).
    let mut seed = 12345u64;
    let mut noise = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.02
    };
    let x: Vec<f64> = (0..1000)
        .map(|i| (w * i as f64 * dt).sin() + noise())
        .collect();
    let s = savitzky_golay(&x, dt, 25, 3);
    let mut worst_d1 = 0.0f64;
    for i in 100..900 {
        let t = i as f64 * dt;
        worst_d1 = worst_d1.max((s.d1[i] - w * (w * t).cos()).abs());
    }
    // Window 0.51 s, cubic: white-noise gain on d1 is sqrt(sum w1^2) ~ 0.6 / s per unit
    // noise, so ~0.004 rms here; the bias on a 0.5 Hz sine is below 1e-3.
    assert!(worst_d1 < 0.03 * w, "worst derivative error {worst_d1}");
}
