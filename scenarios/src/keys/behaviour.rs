//! The scenario keys of people's behaviour (`[crowd]` shares of children, coats, trolleys,
//! talking groups and pauses) and of the clutter of real places (`[hall] clutter`), for
//! `qftr scenarios --keys`; the models are in `qftr_sim::behaviour` and `qftr_sim::clutter`.
//! Every share defaults to 0 and the clutter style to none: the built-ins are as before.

use crate::keys::kind::{KeyDoc, KeyKind, f, k};

/// The behaviour keys, in `--keys` order.
pub fn keys() -> Vec<KeyDoc> {
    vec![
        k(
            "hall.clutter",
            KeyKind::Enum(&qftr_sim::clutter::ClutterStyle::NAMES),
            "a room type's leg-scale clutter added to the hall, about 5-8 groups per 100 m^2 (office: desks with side chairs, bins, bags, coat stands; ward: IV poles, chairs, bins, railings, plants; atrium: plant pots, benches, poles, railings; station: rows of stanchions, bins, bags, railings, benches; cafe: tables with stools and chairs); chair and stool legs 1-2 cm radius, 0.4-0.5 m apart",
        ),
        k(
            "crowd.children_share",
            f(0.0, 1.0),
            "share of people who are children (hip 0.55-0.7 m, legs 12-18 cm apart and thinner, faster steps); a group with a child walks at 0.75 of its speed",
        ),
        k(
            "crowd.coat_share",
            f(0.0, 1.0),
            "share of adults in long coats or skirts: from the hem (0.1-0.45 m) to the hip the lasers see both legs as one wide blob that moves with them",
        ),
        k(
            "crowd.trolley_share",
            f(0.0, 1.0),
            "share of walkers alone who push a trolley (0.7 x 0.45 m, 0.1-1.0 m high) or pull a case (0.4 x 0.25 m, up to 0.65 m): a moving object labelled as its person's",
        ),
        k(
            "crowd.talk_share",
            f(0.0, 1.0),
            "share of groups of 2 or more that stop once on their way and talk standing in a ring (members 0.75 m apart, facing its centre), clear of the robot's lane",
        ),
        k(
            "crowd.talk_min_s",
            f(0.0, 600.0),
            "shortest talk, seconds (> 0, <= talk_max_s)",
        ),
        k("crowd.talk_max_s", f(0.0, 600.0), "longest talk, seconds"),
        k(
            "crowd.pause_share",
            f(0.0, 1.0),
            "share of walkers alone who stop once, stand shifting their weight from leg to leg, look round, turn (3 in 10 turn back) and walk on",
        ),
        k(
            "crowd.pause_min_s",
            f(0.0, 600.0),
            "shortest pause, seconds (> 0, <= pause_max_s)",
        ),
        k("crowd.pause_max_s", f(0.0, 600.0), "longest pause, seconds"),
    ]
}
