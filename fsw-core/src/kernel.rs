//! The Cortex-M4F kernels of the flight core's two hot sums (its only
//! assembly, and its only `unsafe`): the 8-output planned sum of
//! `EvaluationPlan`, and the decision samples' speed and angle through the
//! conditioned expansion (`DecisionWorkspace`).
//!
//! **8 outputs.**
//! Two terms per loop turn: per term one `ldm` of its two addresses, the
//! parent's product and the basis value loaded and multiplied; both
//! products stored by one `vstm`, both terms' 16 coefficients loaded by one
//! `vldm`, and 16 `vmla.f32`: 14 instructions a term (the floating-point
//! registers it uses saved and restored around the loop). The second term
//! of a pair must not be the first's child (its parent's product is loaded
//! before the pair's are stored): in canonical order only term 1 is term
//! 0's child, so the pairs start at term 1; `EvaluationPlan::prepare` checks
//! it for every plan. `vmla.f32` rounds the product before the addition, exactly as
//! the portable loop's `acc + c · p` does, and the terms are summed in the
//! same order: the kernel's sums are the portable loop's bit for bit (the
//! on-target checks compare them, and compare them with the host's).
//!
//! **Four samples.**
//! The decision's quasi-Monte Carlo samples go through the conditioned
//! expansion four at a time (one lane each): per term one `ldm` of its two
//! slot addresses, one `vldm` of its two coefficients (speed, angle), one
//! `vldm` each of the four parents' products and the four basis values,
//! four products, one `vstm` of them when the term is a parent, and eight
//! `vmla.f32`: 17 instructions a term for four samples. Each lane is the
//! portable loop's operations in the same order, bit for bit.

use tables::capacity::MAX_TERMS;

/// Σ_terms c_t · p_t into `out[..8]`, p_t = *parent_t · *basis_t stored in
/// `products[t]`; false (nothing done) if the arrays do not fit together.
///
/// `addresses[t]` must hold the addresses of `t`'s parent product (inside
/// `products`, a term before `t` and not `t − 1` for even `t`, or the slot
/// holding 1) and of its basis value (inside `basis`); `EvaluationPlan`
/// builds them from its own buffers' addresses, checked before every call.
#[allow(unsafe_code)]
pub(crate) fn planned_sum_8(
    addresses: &[[u32; 2]],
    coefficients: &[f32],
    products: &mut [f32; 2048],
    basis: &[f32; 512],
    out: &mut [f32],
) -> bool {
    let terms = addresses.len();
    if terms == 0
        || terms > MAX_TERMS
        || coefficients.len() < terms.saturating_mul(8)
        || out.len() < 8
        || terms > products.len()
    {
        return false;
    }
    let mut accumulators = [0.0f32; 8];
    // One term in Rust, the same operations as the portable loop.
    let term = |t: usize, accumulators: &mut [f32; 8], products: &mut [f32; 2048]| {
        let (Some(&[parent, slot]), Some(row)) =
            (addresses.get(t), coefficients.get(t * 8..t * 8 + 8))
        else {
            return;
        };
        // The addresses back to indices into the two buffers.
        let index = |address: u32, base: *const f32| {
            (address.wrapping_sub(base.addr() as u32) / 4) as usize
        };
        let parent = products
            .get(index(parent, products.as_ptr()))
            .copied()
            .unwrap_or(f32::NAN);
        let value = basis
            .get(index(slot, basis.as_ptr()))
            .copied()
            .unwrap_or(f32::NAN);
        let product = parent * value;
        if let Some(target) = products.get_mut(t) {
            *target = product;
        }
        for (accumulator, &c) in accumulators.iter_mut().zip(row) {
            *accumulator += c * product;
        }
    };
    // Term 0 (the second term's parent in canonical order), then pairs
    // from term 1, then an odd last term.
    term(0, &mut accumulators, products);
    let pairs = (terms - 1) / 2;
    if pairs > 0 {
        let (Some(pair_addresses), Some(pair_coefficients), Some(pair_products)) = (
            addresses.get(1..),
            coefficients.get(8..),
            products.get_mut(1..),
        ) else {
            return false;
        };
        // SAFETY: the loop reads 2 × `pairs` address pairs from
        // `addresses[1..]` and 16 × `pairs` floats from `coefficients[8..]`
        // (both checked long enough above), writes 2 × `pairs` < `terms`
        // floats into `products[1..]`, reads one float at each address of
        // a pair — by the contract above inside `products` (written
        // before: a parent precedes its term and is not the term just
        // before it in the pair) or `basis` — and loads and stores the 8
        // accumulators. The floating-point registers it uses are saved on
        // the stack and restored; the core registers are declared.
        unsafe {
            core::arch::asm!(
                "vpush {{s16-s31}}",
                "vpush {{s0-s15}}",
                "vldmia {acc}, {{s24-s31}}",
                "2:",
                "ldmia {addr}!, {{r4, r5}}",
                "vldr s16, [r4]",
                "vldr s18, [r5]",
                "vmul.f32 s16, s16, s18",
                "ldmia {addr}!, {{r4, r5}}",
                "vldr s17, [r4]",
                "vldr s19, [r5]",
                "vmul.f32 s17, s17, s19",
                "vstmia {prod}!, {{s16-s17}}",
                "vldmia {coef}!, {{s0-s15}}",
                "vmla.f32 s24, s0, s16",
                "vmla.f32 s25, s1, s16",
                "vmla.f32 s26, s2, s16",
                "vmla.f32 s27, s3, s16",
                "vmla.f32 s28, s4, s16",
                "vmla.f32 s29, s5, s16",
                "vmla.f32 s30, s6, s16",
                "vmla.f32 s31, s7, s16",
                "vmla.f32 s24, s8, s17",
                "vmla.f32 s25, s9, s17",
                "vmla.f32 s26, s10, s17",
                "vmla.f32 s27, s11, s17",
                "vmla.f32 s28, s12, s17",
                "vmla.f32 s29, s13, s17",
                "vmla.f32 s30, s14, s17",
                "vmla.f32 s31, s15, s17",
                "subs {n}, {n}, #1",
                "bne 2b",
                "vstmia {acc}, {{s24-s31}}",
                "vpop {{s0-s15}}",
                "vpop {{s16-s31}}",
                "/* the basis buffer, read through the addresses: {basis} */",
                addr = inout(reg) pair_addresses.as_ptr() => _,
                coef = inout(reg) pair_coefficients.as_ptr() => _,
                prod = inout(reg) pair_products.as_mut_ptr() => _,
                n = inout(reg) pairs => _,
                acc = in(reg) accumulators.as_mut_ptr(),
                basis = in(reg) basis.as_ptr(),
                // The pair: r4 the parent's product, r5 the basis value
                // (ldm fills the lower-numbered register first).
                out("r4") _,
                out("r5") _,
            );
        }
    }
    if (terms - 1) % 2 == 1 {
        term(terms - 1, &mut accumulators, products);
    }
    for (o, a) in out.iter_mut().zip(accumulators) {
        *o = a;
    }
    true
}

/// One term of the four-lane sum: its addresses and coefficients, the four
/// parents' products times the four basis values, the products stored
/// when `$store` (one `vstm`), and the eight multiply-adds.
macro_rules! lanes_term {
    ($store:literal) => {
        concat!(
            "ldmia {plan}!, {{r4, r5}}\n",
            "vldmia {plan}!, {{s0-s1}}\n",
            "vldmia r4, {{s4-s7}}\n",
            "vldmia r5, {{s8-s11}}\n",
            "vmul.f32 s4, s4, s8\n",
            "vmul.f32 s5, s5, s9\n",
            "vmul.f32 s6, s6, s10\n",
            "vmul.f32 s7, s7, s11\n",
            $store,
            "vmla.f32 s16, s0, s4\n",
            "vmla.f32 s17, s0, s5\n",
            "vmla.f32 s18, s0, s6\n",
            "vmla.f32 s19, s0, s7\n",
            "vmla.f32 s20, s1, s4\n",
            "vmla.f32 s21, s1, s5\n",
            "vmla.f32 s22, s1, s6\n",
            "vmla.f32 s23, s1, s7\n",
        )
    };
}

/// The decision samples' sums, four samples (lanes) at once:
/// Σ_terms (c_speed, c_angle) · p_t per lane, with p_t = *parent_t · *basis_t
/// stored in `values[t]` (all four lanes) for the first `stored` terms
/// (the later ones are nobody's parent). `plan[t]` is (parent product
/// address, basis value address, c_speed bits, c_angle bits); the addresses
/// of slots inside `values` (`DecisionWorkspace` builds every reference
/// as the address of `values` plus 16 × a slot number below 1024, and
/// re-bases them whenever `values` has moved), a parent's before its term
/// and among the first `stored`. `None` if the plan is longer than the
/// products' part of `values`.
///
/// 17 instructions a term for the four samples (16 without the store):
/// its two addresses by one `ldm`, its two coefficients by one `vldm`, the
/// four parents' products and the four basis values by one `vldm` each,
/// four `vmul.f32`, one `vstm` of the four products and eight `vmla.f32`;
/// stored terms two, the others four to a loop turn. A term is stored
/// before the next one's parent is read. Each lane is the portable loop's
/// operations in the same order.
#[allow(unsafe_code)]
pub(crate) fn sample_sum_lanes(
    plan: &[[u32; 4]],
    stored: usize,
    values: &mut [[f32; 4]; 1024],
) -> Option<([f32; 4], [f32; 4])> {
    let terms = plan.len();
    if terms == 0 || terms > 512 {
        return None;
    }
    let stored = stored.min(terms);
    let free = terms - stored;
    // The eight sums, then the loop counts: stored pairs, a stored odd
    // term (0 or 1), free terms one by one (free mod 4), free quadruples.
    let mut io = [0u32; 12];
    if let Some(counts) = io.get_mut(8..) {
        counts.copy_from_slice(&[
            (stored / 2) as u32,
            (stored % 2) as u32,
            (free % 4) as u32,
            (free / 4) as u32,
        ]);
    }
    // SAFETY: the loops read `stored` + `free` = `terms` entries of
    // `plan`, and four floats at each address of an entry — a slot inside
    // `values`, by the contract above; a parent's slot is written before it
    // is read — write `stored` ≤ 512 slots at the start of `values`, and
    // load and store the eight sums and read the four counts in `io`. The
    // floating-point registers it uses are saved on the stack and
    // restored; the core registers are declared.
    unsafe {
        core::arch::asm!(
            "vpush {{s16-s23}}",
            "vpush {{s0-s11}}",
            "vldmia {io}, {{s16-s23}}",
            "ldr {n}, [{io}, #36]",
            "cmp {n}, #0",
            "beq 1f",
            lanes_term!("vstmia {prod}!, {{s4-s7}}\n"),
            "1:",
            "ldr {n}, [{io}, #32]",
            "cmp {n}, #0",
            "beq 3f",
            "2:",
            lanes_term!("vstmia {prod}!, {{s4-s7}}\n"),
            lanes_term!("vstmia {prod}!, {{s4-s7}}\n"),
            "subs {n}, {n}, #1",
            "bne 2b",
            "3:",
            "ldr {n}, [{io}, #40]",
            "cmp {n}, #0",
            "beq 5f",
            "4:",
            lanes_term!(""),
            "subs {n}, {n}, #1",
            "bne 4b",
            "5:",
            "ldr {n}, [{io}, #44]",
            "cmp {n}, #0",
            "beq 7f",
            "6:",
            lanes_term!(""),
            lanes_term!(""),
            lanes_term!(""),
            lanes_term!(""),
            "subs {n}, {n}, #1",
            "bne 6b",
            "7:",
            "vstmia {io}, {{s16-s23}}",
            "vpop {{s0-s11}}",
            "vpop {{s16-s23}}",
            plan = inout(reg) plan.as_ptr() => _,
            prod = inout(reg) values.as_mut_ptr() => _,
            n = out(reg) _,
            io = in(reg) io.as_mut_ptr(),
            // An entry's addresses: r4 the parent's products, r5 the basis
            // values (ldm fills the lower-numbered register first).
            out("r4") _,
            out("r5") _,
        );
    }
    let [s0, s1, s2, s3, a0, a1, a2, a3, ..] = io.map(f32::from_bits);
    Some(([s0, s1, s2, s3], [a0, a1, a2, a3]))
}
