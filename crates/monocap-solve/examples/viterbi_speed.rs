//! Times the depth-sign Viterbi (`signs::solve_group`) on random groups shaped like a capture's:
//! six limbs, 325 frames, each limb free to switch on about half the frames.
//!
//! `cargo run --release -p monocap-solve --example viterbi_speed`

use monocap_solve::signs::{GroupLimb, solve_group};
use std::time::Instant;

fn main() {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for (k, n, p_switch) in [(6, 325, 0.5), (6, 325, 0.9), (5, 325, 0.5), (6, 2000, 0.5)] {
        let accel: Vec<Vec<[f64; 8]>> = (0..k)
            .map(|_| (0..n).map(|_| std::array::from_fn(|_| rnd())).collect())
            .collect();
        // Runs of switchable frames, as a limb near the image plane stays there a while.
        let may: Vec<Vec<bool>> = (0..k)
            .map(|_| {
                let mut on = false;
                (0..n)
                    .map(|_| {
                        if rnd() < 0.1 {
                            on = rnd() < p_switch;
                        }
                        on
                    })
                    .collect()
            })
            .collect();
        let limbs: Vec<GroupLimb<'_>> = (0..k)
            .map(|j| GroupLimb {
                accel: &accel[j],
                may_switch: &may[j],
            })
            .collect();
        let unary: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..1 << k).map(|_| rnd()).collect())
            .collect();
        let runs = 10;
        let start = Instant::now();
        let mut check = 0usize;
        for _ in 0..runs {
            check += solve_group(&limbs, &unary).states.iter().sum::<usize>();
        }
        let per = start.elapsed().as_secs_f64() / runs as f64;
        println!(
            "k={k} n={n} switch≈{p_switch}: {:.2} ms per solve ({:.1} µs/frame) [{check}]",
            per * 1e3,
            per * 1e6 / n as f64
        );
    }
}
