//! Numbers, amounts, units and durations as recipes write them, in digits or words.

use crate::recipe::lexicon::Lexicon;

/// Reads a duration at `at` ("for three minutes", "about 30 seconds", "2-3 min",
/// "half a minute", "a couple of minutes"): the state it spells and how many words.
pub(crate) fn duration_at(words: &[&str], at: usize, lexicon: &Lexicon) -> Option<(String, usize)> {
    let _ = lexicon;
    let mut i = at;
    let word = |i: usize| words.get(i).copied();
    while word(i).is_some_and(|w| {
        matches!(
            w,
            "for"
                | "about"
                | "around"
                | "approximately"
                | "roughly"
                | "another"
                | "a"
                | "further"
                | "some"
                | "approx"
                | "just"
                | "over"
                | "under"
        )
    }) {
        if word(i) == Some("a") && word(i + 1).and_then(unit).is_some() {
            break;
        }
        i += 1;
    }
    if word(i) == Some("half")
        && word(i + 1) == Some("a")
        && word(i + 2).and_then(unit) == Some("minute")
    {
        return Some(("thirty-seconds".to_string(), i + 3 - at));
    }
    let (count, used) = match word(i)? {
        "a" | "an" | "one" => (1, 1),
        "couple" if word(i + 1) == Some("of") => (2, 2),
        w => (amount(w)?, 1),
    };
    let mut j = i + used;
    // "3 to 4 minutes", "3 or 4 minutes": the upper end.
    let mut count = count;
    if matches!(word(j), Some("to" | "or" | "-"))
        && let Some(upper) = word(j + 1).and_then(amount)
    {
        count = upper;
        j += 2;
    }
    if word(j).is_some_and(|w| matches!(w, "more" | "further" | "extra")) {
        j += 1;
    }
    let unit = unit(word(j)?)?;
    let plural = if count == 1 { "" } else { "s" };
    let (count, unit) = if unit == "second" && count >= 60 && count % 60 == 0 {
        (count / 60, "minute")
    } else {
        (count, unit)
    };
    let plural = if unit == "minute" && count == 1 {
        ""
    } else {
        plural
    };
    Some((format!("{}-{unit}{plural}", spell(count)?), j + 1 - at))
}

/// A whole number, or the upper end of a range written `2-3`.
pub(super) fn amount(word: &str) -> Option<u32> {
    if let Some((_, high)) = word.split_once('-')
        && let Some(n) = number(high)
        && word.chars().next().is_some_and(|c| c.is_ascii_digit())
    {
        return Some(n);
    }
    number(word)
}

pub(super) fn unit(word: &str) -> Option<&'static str> {
    match word {
        "second" | "seconds" | "sec" | "secs" | "s" => Some("second"),
        "minute" | "minutes" | "min" | "mins" | "m" => Some("minute"),
        "hour" | "hours" | "h" | "hr" | "hrs" => Some("hour"),
        _ => None,
    }
}

pub(super) const ONES: [&str; 20] = [
    "zero",
    "one",
    "two",
    "three",
    "four",
    "five",
    "six",
    "seven",
    "eight",
    "nine",
    "ten",
    "eleven",
    "twelve",
    "thirteen",
    "fourteen",
    "fifteen",
    "sixteen",
    "seventeen",
    "eighteen",
    "nineteen",
];
pub(super) const TENS: [&str; 10] = [
    "", "", "twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety",
];

/// A number written in digits or words ("3", "three", "twenty-five").
pub fn number(word: &str) -> Option<u32> {
    if let Ok(n) = word.parse::<u32>() {
        return Some(n);
    }
    if let Some(n) = ONES.iter().position(|w| *w == word) {
        return Some(n as u32);
    }
    if let Some(n) = TENS.iter().position(|w| !w.is_empty() && *w == word) {
        return Some(10 * n as u32);
    }
    let (tens, ones) = word.split_once('-')?;
    let tens = TENS.iter().position(|w| !w.is_empty() && *w == tens)?;
    let ones = ONES
        .iter()
        .position(|w| *w == ones)
        .filter(|n| (1..10).contains(n))?;
    Some((10 * tens + ones) as u32)
}

/// A number spelled out in words, up to ninety-nine.
pub fn spell(n: u32) -> Option<String> {
    match n {
        0..=19 => Some(ONES[n as usize].to_string()),
        20..=99 if n.is_multiple_of(10) => Some(TENS[(n / 10) as usize].to_string()),
        20..=99 => Some(format!(
            "{}-{}",
            TENS[(n / 10) as usize],
            ONES[(n % 10) as usize]
        )),
        _ => None,
    }
}
