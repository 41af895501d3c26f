//! Coefficients of the Dormand–Prince 8(5,3) pair with its 7th-order
//! continuous extension, as published with Hairer's `dop853` (Hairer, Nørsett
//! & Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., §II.10).
//!
//! Stages are numbered from 0 here (stage `s` in the book is index `s − 1`):
//!
//! - stages 0–11 are the twelve stages of the 8th-order step; stage 11 sits
//!   at `c = 1`;
//! - stage 12 is `f(t + h, y₁)` at the new solution (first same as last: it
//!   is stage 0 of the next step);
//! - stages 13–15 are the three extra stages of the dense output.
//!
//! Every row of the Runge–Kutta matrix is stored sparse, as the list of stage
//! indices it uses and their weights, so the stepper never multiplies by a
//! structural zero and the order-condition tests read the very same numbers.

#![allow(
    clippy::excessive_precision,
    reason = "coefficients keep the published digits so they can be checked against the source"
)]

/// One sparse linear combination of stage derivatives: `Σⱼ weights[j] · k[stages[j]]`.
#[derive(Debug, Clone, Copy)]
pub(super) struct StageCombination<const M: usize> {
    /// Indices of the stages used, in increasing order.
    pub stages: [usize; M],
    /// Weight of each stage in `stages`.
    pub weights: [f64; M],
}

/// Nodes `c` of stages 0–15 (fraction of the step at which each stage is evaluated).
pub(super) const NODES: [f64; 16] = [
    0.0,
    0.526001519587677318785587544488e-1,
    0.789002279381515978178381316732e-1,
    0.118350341907227396726757197510,
    0.281649658092772603273242802490,
    0.333333333333333333333333333333,
    0.25,
    0.307692307692307692307692307692,
    0.651282051282051282051282051282,
    0.6,
    0.857142857142857142857142857142,
    1.0,
    1.0,
    0.1,
    0.2,
    0.777777777777777777777777777778,
];

/// Row of stage 1.
pub(super) const STAGE_1: StageCombination<1> = StageCombination {
    stages: [0],
    weights: [5.26001519587677318785587544488e-2],
};

/// Row of stage 2.
pub(super) const STAGE_2: StageCombination<2> = StageCombination {
    stages: [0, 1],
    weights: [
        1.97250569845378994544595329183e-2,
        5.91751709536136983633785987549e-2,
    ],
};

/// Row of stage 3.
pub(super) const STAGE_3: StageCombination<2> = StageCombination {
    stages: [0, 2],
    weights: [
        2.95875854768068491816892993775e-2,
        8.87627564304205475450678981324e-2,
    ],
};

/// Row of stage 4.
pub(super) const STAGE_4: StageCombination<3> = StageCombination {
    stages: [0, 2, 3],
    weights: [
        2.41365134159266685502369798665e-1,
        -8.84549479328286085344864962717e-1,
        9.24834003261792003115737966543e-1,
    ],
};

/// Row of stage 5.
pub(super) const STAGE_5: StageCombination<3> = StageCombination {
    stages: [0, 3, 4],
    weights: [
        3.7037037037037037037037037037e-2,
        1.70828608729473871279604482173e-1,
        1.25467687566822425016691814123e-1,
    ],
};

/// Row of stage 6.
pub(super) const STAGE_6: StageCombination<4> = StageCombination {
    stages: [0, 3, 4, 5],
    weights: [
        3.7109375e-2,
        1.70252211019544039314978060272e-1,
        6.02165389804559606850219397283e-2,
        -1.7578125e-2,
    ],
};

/// Row of stage 7.
pub(super) const STAGE_7: StageCombination<5> = StageCombination {
    stages: [0, 3, 4, 5, 6],
    weights: [
        3.70920001185047927108779319836e-2,
        1.70383925712239993810214054705e-1,
        1.07262030446373284651809199168e-1,
        -1.53194377486244017527936158236e-2,
        8.27378916381402288758473766002e-3,
    ],
};

/// Row of stage 8.
pub(super) const STAGE_8: StageCombination<6> = StageCombination {
    stages: [0, 3, 4, 5, 6, 7],
    weights: [
        6.24110958716075717114429577812e-1,
        -3.36089262944694129406857109825,
        -8.68219346841726006818189891453e-1,
        2.75920996994467083049415600797e1,
        2.01540675504778934086186788979e1,
        -4.34898841810699588477366255144e1,
    ],
};

/// Row of stage 9.
pub(super) const STAGE_9: StageCombination<7> = StageCombination {
    stages: [0, 3, 4, 5, 6, 7, 8],
    weights: [
        4.77662536438264365890433908527e-1,
        -2.48811461997166764192642586468,
        -5.90290826836842996371446475743e-1,
        2.12300514481811942347288949897e1,
        1.52792336328824235832596922938e1,
        -3.32882109689848629194453265587e1,
        -2.03312017085086261358222928593e-2,
    ],
};

/// Row of stage 10.
pub(super) const STAGE_10: StageCombination<8> = StageCombination {
    stages: [0, 3, 4, 5, 6, 7, 8, 9],
    weights: [
        -9.3714243008598732571704021658e-1,
        5.18637242884406370830023853209,
        1.09143734899672957818500254654,
        -8.14978701074692612513997267357,
        -1.85200656599969598641566180701e1,
        2.27394870993505042818970056734e1,
        2.49360555267965238987089396762,
        -3.0467644718982195003823669022,
    ],
};

/// Row of stage 11 (at `c = 1`).
pub(super) const STAGE_11: StageCombination<9> = StageCombination {
    stages: [0, 3, 4, 5, 6, 7, 8, 9, 10],
    weights: [
        2.27331014751653820792359768449,
        -1.05344954667372501984066689879e1,
        -2.00087205822486249909675718444,
        -1.79589318631187989172765950534e1,
        2.79488845294199600508499808837e1,
        -2.85899827713502369474065508674,
        -8.87285693353062954433549289258,
        1.23605671757943030647266201528e1,
        6.43392746015763530355970484046e-1,
    ],
};

/// Weights `b` of the 8th-order solution (also the row of stage 12).
pub(super) const SOLUTION: StageCombination<8> = StageCombination {
    stages: [0, 5, 6, 7, 8, 9, 10, 11],
    weights: [
        5.42937341165687622380535766363e-2,
        4.45031289275240888144113950566,
        1.89151789931450038304281599044,
        -5.8012039600105847814672114227,
        3.1116436695781989440891606237e-1,
        -1.52160949662516078556178806805e-1,
        2.01365400804030348374776537501e-1,
        4.47106157277725905176885569043e-2,
    ],
};

/// Weights of the embedded 3rd-order solution on stages 0, 8 and 11.
const THIRD_ORDER_WEIGHTS: [f64; 3] = [
    0.244094488188976377952755905512,
    0.733846688281611857341361741547,
    0.220588235294117647058823529412e-1,
];

/// Difference between the 8th-order and the embedded 3rd-order weights: the
/// 3rd-order error estimate `err₃ = h Σ (b − b̂₃) k`.
pub(super) const ERROR_THIRD_ORDER: StageCombination<8> = StageCombination {
    stages: SOLUTION.stages,
    weights: [
        SOLUTION.weights[0] - THIRD_ORDER_WEIGHTS[0],
        SOLUTION.weights[1],
        SOLUTION.weights[2],
        SOLUTION.weights[3],
        SOLUTION.weights[4] - THIRD_ORDER_WEIGHTS[1],
        SOLUTION.weights[5],
        SOLUTION.weights[6],
        SOLUTION.weights[7] - THIRD_ORDER_WEIGHTS[2],
    ],
};

/// Difference between the 8th-order and the embedded 5th-order weights: the
/// 5th-order error estimate `err₅ = h Σ (b − b̂₅) k`.
pub(super) const ERROR_FIFTH_ORDER: StageCombination<8> = StageCombination {
    stages: SOLUTION.stages,
    weights: [
        0.1312004499419488073250102996e-1,
        -0.1225156446376204440720569753e1,
        -0.4957589496572501915214079952,
        0.1664377182454986536961530415e1,
        -0.3503288487499736816886487290,
        0.3341791187130174790297318841,
        0.8192320648511571246570742613e-1,
        -0.2235530786388629525884427845e-1,
    ],
};

/// Row of dense-output stage 13 (at `c = 0.1`).
pub(super) const STAGE_13: StageCombination<8> = StageCombination {
    stages: [0, 6, 7, 8, 9, 10, 11, 12],
    weights: [
        5.61675022830479523392909219681e-2,
        2.53500210216624811088794765333e-1,
        -2.46239037470802489917441475441e-1,
        -1.24191423263816360469010140626e-1,
        1.5329179827876569731206322685e-1,
        8.20105229563468988491666602057e-3,
        7.56789766054569976138603589584e-3,
        -8.298e-3,
    ],
};

/// Row of dense-output stage 14 (at `c = 0.2`).
pub(super) const STAGE_14: StageCombination<8> = StageCombination {
    stages: [0, 5, 6, 7, 10, 11, 12, 13],
    weights: [
        3.18346481635021405060768473261e-2,
        2.83009096723667755288322961402e-2,
        5.35419883074385676223797384372e-2,
        -5.49237485713909884646569340306e-2,
        -1.08347328697249322858509316994e-4,
        3.82571090835658412954920192323e-4,
        -3.40465008687404560802977114492e-4,
        1.41312443674632500278074618366e-1,
    ],
};

/// Row of dense-output stage 15 (at `c = 7/9`).
pub(super) const STAGE_15: StageCombination<8> = StageCombination {
    stages: [0, 5, 6, 7, 8, 12, 13, 14],
    weights: [
        -4.28896301583791923408573538692e-1,
        -4.69762141536116384314449447206,
        7.68342119606259904184240953878,
        4.06898981839711007970213554331,
        3.56727187455281109270669543021e-1,
        -1.39902416515901462129418009734e-3,
        2.9475147891527723389556272149,
        -9.15095847217987001081870187138,
    ],
};

/// Stages used by the four higher dense-output coefficients.
const DENSE_STAGES: [usize; 12] = [0, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15];

/// The four higher coefficients of the 7th-order continuous extension
/// (`d₄ … d₇` in `dop853`), each a combination of stages 0 and 5–15.
pub(super) const DENSE: [StageCombination<12>; 4] = [
    StageCombination {
        stages: DENSE_STAGES,
        weights: [
            -0.84289382761090128651353491142e1,
            0.56671495351937776962531783590,
            -0.30689499459498916912797304727e1,
            0.23846676565120698287728149680e1,
            0.21170345824450282767155149946e1,
            -0.87139158377797299206789907490,
            0.22404374302607882758541771650e1,
            0.63157877876946881815570249290,
            -0.88990336451333310820698117400e-1,
            0.18148505520854727256656404962e2,
            -0.91946323924783554000451984436e1,
            -0.44360363875948939664310572000e1,
        ],
    },
    StageCombination {
        stages: DENSE_STAGES,
        weights: [
            0.10427508642579134603413151009e2,
            0.24228349177525818288430175319e3,
            0.16520045171727028198505394887e3,
            -0.37454675472269020279518312152e3,
            -0.22113666853125306036270938578e2,
            0.77334326684722638389603898808e1,
            -0.30674084731089398182061213626e2,
            -0.93321305264302278729567221706e1,
            0.15697238121770843886131091075e2,
            -0.31139403219565177677282850411e2,
            -0.93529243588444783865713862664e1,
            0.35816841486394083752465898540e2,
        ],
    },
    StageCombination {
        stages: DENSE_STAGES,
        weights: [
            0.19985053242002433820987653617e2,
            -0.38703730874935176555105901742e3,
            -0.18917813819516756882830838328e3,
            0.52780815920542364900561016686e3,
            -0.11573902539959630126141871134e2,
            0.68812326946963000169666922661e1,
            -0.10006050966910838403183860980e1,
            0.77771377980534432092869265740,
            -0.27782057523535084065932004339e1,
            -0.60196695231264120758267380846e2,
            0.84320405506677161018159903784e2,
            0.11992291136182789328035130030e2,
        ],
    },
    StageCombination {
        stages: DENSE_STAGES,
        weights: [
            -0.25693933462703749003312586129e2,
            -0.15418974869023643374053993627e3,
            -0.23152937917604549567536039109e3,
            0.35763911791061412378285349910e3,
            0.93405324183624310003907691704e2,
            -0.37458323136451633156875139351e2,
            0.10409964950896230045147246184e3,
            0.29840293426660503123344363579e2,
            -0.43533456590011143754432175058e2,
            0.96324553959188282948394950600e2,
            -0.39177261675615439165231486172e2,
            -0.14972683625798562581422125276e3,
        ],
    },
];

#[cfg(test)]
mod tests {
    //! Order conditions checked on the stored coefficients. They catch a
    //! mistyped digit anywhere in the tableau: each condition is an exact
    //! rational identity that the published coefficients satisfy to about
    //! 1e-15.

    use super::*;

    /// The full (dense) Runge–Kutta matrix of stages 0–15, assembled from the sparse rows.
    fn runge_kutta_matrix() -> [[f64; 16]; 16] {
        let mut a = [[0.0; 16]; 16];
        fn put<const M: usize>(row: &mut [f64; 16], combination: &StageCombination<M>) {
            for (&stage, &weight) in combination.stages.iter().zip(&combination.weights) {
                row[stage] = weight;
            }
        }
        put(&mut a[1], &STAGE_1);
        put(&mut a[2], &STAGE_2);
        put(&mut a[3], &STAGE_3);
        put(&mut a[4], &STAGE_4);
        put(&mut a[5], &STAGE_5);
        put(&mut a[6], &STAGE_6);
        put(&mut a[7], &STAGE_7);
        put(&mut a[8], &STAGE_8);
        put(&mut a[9], &STAGE_9);
        put(&mut a[10], &STAGE_10);
        put(&mut a[11], &STAGE_11);
        put(&mut a[12], &SOLUTION);
        put(&mut a[13], &STAGE_13);
        put(&mut a[14], &STAGE_14);
        put(&mut a[15], &STAGE_15);
        a
    }

    fn dense_weights<const M: usize>(combination: &StageCombination<M>) -> [f64; 16] {
        let mut w = [0.0; 16];
        for (&stage, &weight) in combination.stages.iter().zip(&combination.weights) {
            w[stage] = weight;
        }
        w
    }

    #[test]
    fn row_sums_equal_nodes() {
        let a = runge_kutta_matrix();
        for (stage, row) in a.iter().enumerate() {
            let sum: f64 = row.iter().sum();
            assert!(
                (sum - NODES[stage]).abs() < 1e-14,
                "stage {stage}: row sum {sum} vs node {}",
                NODES[stage]
            );
        }
    }

    #[test]
    fn quadrature_conditions_of_the_eighth_order_solution() {
        // Σ b_i c_i^(q−1) = 1/q for q = 1..8.
        let b = dense_weights(&SOLUTION);
        for q in 1..=8 {
            let sum: f64 = b
                .iter()
                .zip(&NODES)
                .map(|(bi, ci)| bi * ci.powi(q - 1))
                .sum();
            assert!((sum - 1.0 / f64::from(q)).abs() < 1e-14, "q = {q}: {sum}");
        }
    }

    #[test]
    fn stage_order_conditions_of_the_eighth_order_solution() {
        // Σ b_i a_ij c_j^(q−1) = 1/(q(q+1)) for q = 1..7 (the Σ b a c^(q−1) family).
        let a = runge_kutta_matrix();
        let b = dense_weights(&SOLUTION);
        for q in 1..=7 {
            let mut sum = 0.0;
            for i in 0..12 {
                for j in 0..12 {
                    sum += b[i] * a[i][j] * NODES[j].powi(q - 1);
                }
            }
            let expected = 1.0 / f64::from(q * (q + 1));
            assert!(
                (sum - expected).abs() < 1e-13,
                "q = {q}: {sum} vs {expected}"
            );
        }
    }

    #[test]
    fn error_estimates_vanish_on_low_degree_quadrature() {
        // b − b̂ integrates polynomials of degree < p̂ exactly (zero weight sum).
        let e5 = dense_weights(&ERROR_FIFTH_ORDER);
        for q in 1..=5 {
            let sum: f64 = e5.iter().zip(&NODES).map(|(e, c)| e * c.powi(q - 1)).sum();
            assert!(sum.abs() < 1e-13, "5th-order estimate, q = {q}: {sum}");
        }
        let e3 = dense_weights(&ERROR_THIRD_ORDER);
        for q in 1..=3 {
            let sum: f64 = e3.iter().zip(&NODES).map(|(e, c)| e * c.powi(q - 1)).sum();
            assert!(sum.abs() < 1e-13, "3rd-order estimate, q = {q}: {sum}");
        }
        // …and they are genuine estimates, not identically zero at the next degree.
        let sum: f64 = e5.iter().zip(&NODES).map(|(e, c)| e * c.powi(5)).sum();
        assert!(sum.abs() > 1e-6, "5th-order estimate is degenerate: {sum}");
    }
}
