//! Mutations: structure-aware for YAML (the tree is parsed, changed node by node and written
//! back) and for the binary formats (length fields, image headers), plus byte-level damage
//! for every input. Every choice comes from one seeded generator.

use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde_yaml::{Mapping, Value};

/// Values that break naive readers: non-finite and extreme numbers, wrong types, hostile
/// strings.
fn hostile_value(rng: &mut ChaCha8Rng) -> Value {
    let numbers = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.0,
        -0.0,
        -1.0,
        1e308,
        -1e308,
        1e-308,
        9.0e15,
        4294967296.0,
    ];
    match rng.gen_range(0..12) {
        0..=3 => Value::from(*numbers.choose(rng).unwrap()),
        4 => Value::from(i64::MAX),
        5 => Value::from(u64::MAX),
        6 => Value::from(-1i64),
        7 => Value::String(
            [
                "",
                "../../etc/passwd",
                "/tmp/x",
                "a:b",
                "\u{0}",
                "nowhere",
                "tag99h99",
            ]
            .choose(rng)
            .unwrap()
            .to_string(),
        ),
        8 => Value::String("x".repeat(rng.gen_range(100..20_000))),
        9 => Value::Null,
        10 => Value::Bool(rng.gen()),
        _ => Value::Sequence(Vec::new()),
    }
}

/// The number of nodes of a tree (each mapping value and sequence item counts).
fn count(v: &Value) -> usize {
    1 + match v {
        Value::Sequence(s) => s.iter().map(count).sum(),
        Value::Mapping(m) => m.values().map(count).sum(),
        Value::Tagged(t) => count(&t.value),
        _ => 0,
    }
}

/// The `k`-th node in pre-order.
fn nth(v: &Value, k: &mut usize) -> Option<Value> {
    if *k == 0 {
        return Some(v.clone());
    }
    *k -= 1;
    match v {
        Value::Sequence(s) => s.iter().find_map(|c| nth(c, k)),
        Value::Mapping(m) => m.values().find_map(|c| nth(c, k)),
        Value::Tagged(t) => nth(&t.value, k),
        _ => None,
    }
}

/// Calls `f` on the `k`-th node in pre-order; whether there was one.
fn at_nth(v: &mut Value, k: &mut usize, f: &mut dyn FnMut(&mut Value)) -> bool {
    if *k == 0 {
        f(v);
        return true;
    }
    *k -= 1;
    match v {
        Value::Sequence(s) => s.iter_mut().any(|c| at_nth(c, k, f)),
        Value::Mapping(m) => m.values_mut().any(|c| at_nth(c, k, f)),
        Value::Tagged(t) => at_nth(&mut t.value, k, f),
        _ => false,
    }
}

/// Applies one structural change to a random node of `root`.
fn mutate_node(root: &mut Value, rng: &mut ChaCha8Rng) {
    let n = count(root);
    let donor = nth(root, &mut rng.gen_range(0..n));
    let mut k = rng.gen_range(0..n);
    at_nth(root, &mut k, &mut |node| change(node, donor.clone(), rng));
}

/// One change to `node`: a hostile value, another node's value, a removal, a list grown, an
/// unknown key, a scaled number or an edited string, or deep nesting.
fn change(node: &mut Value, donor: Option<Value>, rng: &mut ChaCha8Rng) {
    match rng.gen_range(0..9) {
        0..=2 => *node = hostile_value(rng),
        3 => {
            if let Some(d) = donor {
                *node = d;
            }
        }
        4 => match node {
            Value::Mapping(m) if !m.is_empty() => {
                let key = m.keys().nth(rng.gen_range(0..m.len())).cloned().unwrap();
                m.remove(&key);
            }
            Value::Sequence(s) if !s.is_empty() => {
                s.remove(rng.gen_range(0..s.len()));
            }
            _ => *node = Value::Null,
        },
        5 => match node {
            // A list grown many times over: steps, targets, tags, polyline points.
            Value::Sequence(s) if !s.is_empty() => {
                let item = s[rng.gen_range(0..s.len())].clone();
                let times = *[2usize, 10, 1000].choose(rng).unwrap();
                s.extend(std::iter::repeat_n(item, times));
            }
            _ => *node = Value::Sequence(vec![node.clone(); 3]),
        },
        6 => match node {
            Value::Mapping(m) => {
                m.insert(Value::from("unknwn_key"), Value::from(1));
            }
            _ => {
                let mut m = Mapping::new();
                m.insert(Value::from("x"), node.clone());
                *node = Value::Mapping(m);
            }
        },
        7 => match node {
            Value::Number(x) => {
                let f = x.as_f64().unwrap_or(0.0);
                *node = Value::from(f * [-1.0, 1e6, 1e-6, 1.0 + 1e-12].choose(rng).unwrap());
            }
            Value::String(s) => s.push_str(["..", "/", "_deg", "\u{7f}"].choose(rng).unwrap()),
            _ => {}
        },
        _ => {
            // Nesting: the node wrapped in lists, a few or very many levels.
            let depth = *[3usize, 40, 200].choose(rng).unwrap();
            let mut v = node.clone();
            for _ in 0..depth {
                v = Value::Sequence(vec![v]);
            }
            *node = v;
        }
    }
}

/// Byte-level damage: flips, cuts, repeats, inserted bytes (not UTF-8, brackets, quotes).
pub fn damage_bytes(bytes: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
    if bytes.is_empty() {
        bytes.push(rng.gen());
        return;
    }
    let at = rng.gen_range(0..bytes.len());
    match rng.gen_range(0..7) {
        0 => bytes[at] ^= 1 << rng.gen_range(0..8),
        1 => bytes[at] = rng.gen(),
        2 => bytes.truncate(at),
        3 => {
            let end = (at + rng.gen_range(1..64)).min(bytes.len());
            let slice = bytes[at..end].to_vec();
            for _ in 0..rng.gen_range(1..8) {
                bytes.splice(at..at, slice.iter().copied());
            }
        }
        4 => {
            let insert: &[u8] = [
                &b"\xff\xfe"[..],
                b"[[[[[[[[",
                b"{a: ",
                b"\"",
                b"'",
                b"\n- ",
                b": ",
                b"\x00",
                b"\t",
            ]
            .choose(rng)
            .unwrap();
            bytes.splice(at..at, insert.iter().copied());
        }
        5 => {
            let end = (at + rng.gen_range(1..32)).min(bytes.len());
            bytes.drain(at..end);
        }
        _ => {
            // A 32-bit field set to an extreme: lengths, sizes, counts.
            let v: u32 = *[0u32, 1, 0x7fff_ffff, 0xffff_ffff, 0x0100_0000]
                .choose(rng)
                .unwrap();
            let end = (at + 4).min(bytes.len());
            let le = v.to_le_bytes();
            bytes[at..end].copy_from_slice(&le[..end - at]);
        }
    }
}

/// A YAML seed mutated: its tree changed by one to four structural mutations and written
/// back, then (one time in four) damaged as bytes.
pub fn mutate_yaml(seed: &str, rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut bytes = match serde_yaml::from_str::<Value>(seed) {
        Ok(mut tree) if !tree.is_null() => {
            for _ in 0..rng.gen_range(1..=4) {
                mutate_node(&mut tree, rng);
            }
            serde_yaml::to_string(&tree)
                .unwrap_or_default()
                .into_bytes()
        }
        _ => seed.as_bytes().to_vec(),
    };
    if rng.gen_ratio(1, 4) {
        for _ in 0..rng.gen_range(1..=3) {
            damage_bytes(&mut bytes, rng);
        }
    }
    bytes
}

/// A binary seed damaged one to four times.
pub fn mutate_binary(seed: &[u8], rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for _ in 0..rng.gen_range(1..=4) {
        damage_bytes(&mut bytes, rng);
    }
    bytes
}

/// A PNG seed with its IHDR width and height set (often to extremes) and the chunk's CRC
/// made right again, so the header reader trusts it; sometimes damaged as bytes too.
pub fn mutate_png(seed: &[u8], rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    if bytes.len() >= 33 && &bytes[12..16] == b"IHDR" {
        let sides = [0u32, 1, 4095, 4096, 4097, 20_000, 0x7fff_ffff, 0xffff_ffff];
        let w = *sides.choose(rng).unwrap();
        let h = *sides.choose(rng).unwrap();
        bytes[16..20].copy_from_slice(&w.to_be_bytes());
        bytes[20..24].copy_from_slice(&h.to_be_bytes());
        let crc = crc32(&bytes[12..29]);
        bytes[29..33].copy_from_slice(&crc.to_be_bytes());
    }
    if rng.gen_ratio(1, 2) {
        damage_bytes(&mut bytes, rng);
    }
    bytes
}

/// CRC-32 (IEEE), as PNG chunks carry it.
fn crc32(data: &[u8]) -> u32 {
    let mut crc = 0xffff_ffffu32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

#[test]
fn crc32_matches_the_png_specification_check_value() {
    // The standard check value of CRC-32/ISO-HDLC.
    assert_eq!(crc32(b"123456789"), 0xcbf4_3926);
}
