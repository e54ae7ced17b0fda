//! The script mutator shared by the robustness tests (`tests/mutations.rs`) and the formatter's
//! idempotence test (`tests/fmt.rs`): truncations, deleted and duplicated lines, swapped
//! tokens and garbage bytes, deterministic for a seeded generator.

use rand::Rng;
use rand::rngs::StdRng;

fn floor_boundary(s: &str, mut i: usize) -> usize {
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

const GARBAGE: &[&str] = &[
    "{",
    "}",
    "(",
    ")",
    "[",
    "]",
    ",",
    "->",
    "|",
    "\"",
    "#",
    "..",
    ".",
    "-",
    "+",
    "*",
    "/",
    "^",
    "1e999",
    "-0",
    "NaN",
    "0x1F",
    "9999999999999999999999",
    "é",
    "😀",
    "\u{0}",
    "\t",
    "\r\n",
    "N/m/",
    "deg^",
    "kHz",
    "phase",
    "until",
    "let",
    "task",
    "element",
    "robot",
    "scene",
    "add",
    "move",
    "over",
    "at",
    "m^-",
    "·",
    "\u{feff}",
];

pub fn mutate(text: &str, rng: &mut StdRng) -> String {
    let lines: Vec<&str> = text.lines().collect();
    match rng.random_range(0..7) {
        0 => {
            let at = floor_boundary(text, rng.random_range(0..=text.len()));
            text[..at].to_string()
        }
        1 if !lines.is_empty() => {
            let k = rng.random_range(0..lines.len());
            let mut l = lines.clone();
            l.remove(k);
            l.join("\n")
        }
        2 if !lines.is_empty() => {
            let k = rng.random_range(0..lines.len());
            let mut l = lines.clone();
            l.insert(k, lines[k]);
            l.join("\n")
        }
        3 => {
            let mut toks: Vec<&str> = text.split(' ').collect();
            if toks.len() > 1 {
                let a = rng.random_range(0..toks.len());
                let b = rng.random_range(0..toks.len());
                toks.swap(a, b);
            }
            toks.join(" ")
        }
        4 => {
            let at = floor_boundary(text, rng.random_range(0..=text.len()));
            let g = GARBAGE[rng.random_range(0..GARBAGE.len())];
            format!("{}{g}{}", &text[..at], &text[at..])
        }
        5 => {
            let a = floor_boundary(text, rng.random_range(0..=text.len()));
            let b = floor_boundary(text, (a + rng.random_range(0..40)).min(text.len()));
            format!("{}{}", &text[..a], &text[b..])
        }
        _ => {
            // Several mutations at once.
            let mut t = text.to_string();
            for _ in 0..rng.random_range(2..5) {
                t = mutate_simple(&t, rng);
            }
            t
        }
    }
}

fn mutate_simple(text: &str, rng: &mut StdRng) -> String {
    let at = floor_boundary(text, rng.random_range(0..=text.len()));
    if rng.random_bool(0.5) {
        let g = GARBAGE[rng.random_range(0..GARBAGE.len())];
        format!("{}{g}{}", &text[..at], &text[at..])
    } else {
        let b = floor_boundary(text, (at + rng.random_range(0..12)).min(text.len()));
        format!("{}{}", &text[..at], &text[b..])
    }
}
