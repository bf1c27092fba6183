//! common.wgsl's f16 rounding, the one every pass applies before it stores an f16 texel, against
//! `half`'s (what the CPU backend stores): every bit of the result, over each f16's neighbourhood
//! (ties to even at the midpoints, one f32 ulp either side), the subnormals, the overflow to
//! infinity from 65520 on, infinities, NaNs with payloads in any bits, and a stride through all
//! f32s. Run by mirage-wgsl's interpreter: the formula itself, exactly as WGSL defines its
//! operations (a device's compiler may not reorder integer and select operations).

use mirage_wgsl::{Env, Program, Value};

const COMMON: &str = include_str!("../../../shaders/common.wgsl");

fn round_f16() -> Program {
    let source = format!("{COMMON}\nfn entry(x: f32) -> f32 {{\n    return round_f16(x);\n}}\n");
    let module = naga::front::wgsl::parse_str(&source).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
    Program::new(&module, &info, "entry").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn wgsl_f16_rounding_is_halfs_to_the_bit() {
    let program = round_f16();
    let mut values: Vec<f32> = Vec::new();
    // Every finite f16, the midpoints to its neighbours (ties), and one f32 ulp either side.
    for h in 0..0x7c00u16 {
        let v = half::f16::from_bits(h).to_f32();
        let next = half::f16::from_bits(h + 1).to_f32();
        let mid = (v + next) / 2.0;
        for x in [v, mid, f32::from_bits(mid.to_bits() - 1), f32::from_bits(mid.to_bits() + 1)] {
            values.extend([x, -x]);
        }
    }
    values.extend([65519.996, 65520.0, 1e30, f32::MAX, f32::INFINITY, f32::NEG_INFINITY, f32::MIN_POSITIVE, 1e-45]);
    // NaNs: quiet, signalling with a payload only in the low bits (which the rounding clears).
    values.extend([0x7fc0_0000u32, 0x7f80_0001, 0x7f80_1fff, 0xff80_0001, 0x7fff_ffff].map(f32::from_bits));
    // A stride through every f32 bit pattern.
    values.extend((0..u32::MAX / 65_521).map(|i| f32::from_bits(i.wrapping_mul(65_521))));
    let mut wrong = Vec::new();
    for &x in &values {
        let got = program.call(&[Value::F32(x)], &Env::EMPTY).unwrap().as_f32().unwrap();
        let want = half::f16::from_f32(x).to_f32();
        let same = got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan());
        if !same {
            wrong.push((x, got, want));
        }
    }
    assert!(wrong.is_empty(), "{} of {} values differ, e.g. (x, WGSL, half) {:?}", wrong.len(), values.len(), &wrong[..wrong.len().min(8)]);
}
