//! Events: the header's event section and the EVENT group, to and from [`Trial::events`].

use super::params::strings_param;
use super::HeaderEvent;
use crate::params::{Parameter, Parameters};
use crate::Event;

/// The events a parameter section and header describe.
///
/// The EVENT group wins when it holds any event (EVENT:USED, or else as many as
/// EVENT:TIMES/LABELS hold; never more than its arrays can describe); otherwise the
/// header's events are used (label = the 4-character label, empty context). Times are
/// EVENT:TIMES minutes * 60 + seconds (a 1-D TIMES is read as seconds).
pub fn decode(params: &Parameters, header: &[HeaderEvent]) -> Vec<Event> {
    let from_group = group_events(params);
    if !from_group.is_empty() {
        return from_group;
    }
    header
        .iter()
        .map(|h| Event {
            label: h.label.clone(),
            context: String::new(),
            time: h.time as f64,
            description: String::new(),
        })
        .collect()
}

fn group_events(params: &Parameters) -> Vec<Event> {
    let labels = params.strings("EVENT", "LABELS");
    let contexts = params.strings("EVENT", "CONTEXTS");
    let descriptions = params.strings("EVENT", "DESCRIPTIONS");
    let times_p = params.get("EVENT", "TIMES");
    let times = times_p.and_then(|p| p.as_f64s()).unwrap_or_default();
    let pairs = times_p.is_some_and(|p| p.dims.first() == Some(&2)) || times_p.is_none();
    let from_times = if pairs { times.len() / 2 } else { times.len() };
    let most = from_times.max(labels.len());
    let n = params
        .get("EVENT", "USED")
        .and_then(|p| p.as_count())
        .unwrap_or(most)
        .min(most);
    (0..n)
        .map(|i| {
            let time = if pairs {
                match (times.get(2 * i), times.get(2 * i + 1)) {
                    (Some(m), Some(s)) => m * 60.0 + s,
                    _ => 0.0,
                }
            } else {
                times.get(i).copied().unwrap_or(0.0)
            };
            Event {
                label: labels.get(i).cloned().unwrap_or_default(),
                context: contexts.get(i).cloned().unwrap_or_default(),
                time,
                description: descriptions.get(i).cloned().unwrap_or_default(),
            }
        })
        .collect()
}

/// Writes `events` into the EVENT group (USED, LABELS, CONTEXTS, DESCRIPTIONS, TIMES as
/// [0 minutes, seconds] pairs), keeping every other EVENT parameter, and returns the
/// header events (the first 18, labels cut to 4 characters).
pub fn encode(params: &mut Parameters, events: &[Event]) -> Vec<HeaderEvent> {
    let n = events.len();
    let strings = |f: fn(&Event) -> &str| -> Vec<String> {
        events.iter().map(|e| f(e).to_string()).collect()
    };
    params.set(
        "EVENT",
        Parameter::ints("USED", &[n.min(u16::MAX as usize) as u16 as i16], true),
    );
    params.set("EVENT", strings_param("LABELS", &strings(|e| &e.label)));
    params.set("EVENT", strings_param("CONTEXTS", &strings(|e| &e.context)));
    params.set(
        "EVENT",
        strings_param("DESCRIPTIONS", &strings(|e| &e.description)),
    );
    let times: Vec<f32> = events
        .iter()
        .flat_map(|e| [0.0f32, e.time as f32])
        .collect();
    let mut tp = Parameter::floats("TIMES", &times, false);
    tp.dims = vec![2, n];
    params.set("EVENT", tp);
    events
        .iter()
        .take(super::header::MAX_HEADER_EVENTS)
        .map(|e| HeaderEvent {
            time: e.time as f32,
            display: true,
            label: e.label.chars().take(4).collect(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn group_beats_header_and_roundtrips() {
        let ev = vec![
            Event {
                label: "Foot Strike".into(),
                context: "Left".into(),
                time: 61.5,
                description: "heel".into(),
            },
            Event {
                label: "Foot Off".into(),
                context: "Right".into(),
                time: 0.25,
                description: String::new(),
            },
        ];
        let mut ps = Parameters::default();
        let h = encode(&mut ps, &ev);
        assert_eq!(h[0].label, "Foot");
        assert_eq!(decode(&ps, &h), ev);
        let none = Parameters::default();
        let from_header = decode(&none, &h);
        assert_eq!(from_header[1].label, "Foot");
        assert_eq!(from_header[1].time, 0.25);
    }

    #[test]
    fn lying_used_is_bounded() {
        let mut ps = Parameters::default();
        ps.set("EVENT", Parameter::ints("USED", &[-1], true));
        ps.set("EVENT", Parameter::strings("LABELS", &["A".into()]));
        assert_eq!(decode(&ps, &[]).len(), 1);
    }
}
