"""The community's scheduling and mail semantics (MOOSDB-shaped)."""

from __future__ import annotations

import pytest

from gravitas_smt.errors import InternalError
from gravitas_smt.sim.app import App
from gravitas_smt.sim.community import Community


class Recorder(App):
    def __init__(self, name, subscribe=(), app_tick=1.0, comms_tick=None, posts=None):
        super().__init__(name, app_tick, comms_tick)
        self.subscribe = subscribe
        self.posts = posts or (lambda now: [])
        self.mail = []  # (time received, name, value, source, time stamped)
        self.iterations = []

    def on_startup(self):
        if self.subscribe:
            self.register(*self.subscribe)

    def on_new_mail(self, mail):
        self.mail += [(self.now, m.name, m.value, m.source, m.time) for m in mail]

    def iterate(self, now):
        self.iterations.append(now)
        for name, value in self.posts(now):
            self.notify(name, value)


def test_each_application_iterates_at_its_own_app_tick():
    db = Community()
    fast = db.add(Recorder("fast", app_tick=4.0))
    slow = db.add(Recorder("slow", app_tick=0.5))
    db.run_until(2.0)
    assert fast.iterations == [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0]
    assert slow.iterations == [0.0, 2.0]


def test_a_post_reaches_the_database_at_the_posters_comms_event_and_subscribers_at_theirs():
    db = Community()
    poster = db.add(
        Recorder("poster", app_tick=1.0, comms_tick=0.5, posts=lambda now: [("X", now)])
    )
    reader = db.add(Recorder("reader", subscribe=("X",), app_tick=1.0))
    db.run_until(4.0)
    # posted at t=0 (iterate after the comms event at 0), sent at the comms event at 2, read there
    assert [(t, v) for t, _, v, _, _ in reader.mail] == [
        (2.0, 0.0),
        (2.0, 1.0),
        (4.0, 2.0),
        (4.0, 3.0),
    ]
    # the database stamps the source and the time it accepted the value
    assert {(src, stamp) for _, _, _, src, stamp in reader.mail} == {
        ("poster", 2.0),
        ("poster", 4.0),
    }
    assert db.get("X").value == 3.0 and db.get("X").source == "poster"
    assert poster.mail == []


def test_all_due_applications_send_before_any_receives():
    db = Community()
    late = db.add(Recorder("a_reader", subscribe=("Y",)))
    db.add(Recorder("b_poster", posts=lambda now: [("Y", now)]))
    db.run_until(2.0)
    # the reader comes first in the community, yet gets the mail sent at the same instant
    assert [(t, v) for t, _, v, _, _ in late.mail] == [(1.0, 0.0), (2.0, 1.0)]


def test_registering_delivers_the_current_value_and_only_subscribed_names():
    db = Community()
    db.post("OLD", "hello", source="config")
    db.post("OTHER", 1.0)
    r = db.add(Recorder("r", subscribe=("OLD",)))
    db.run_until(0.0)
    assert [(n, v, s) for _, n, v, s, _ in r.mail] == [("OLD", "hello", "config")]


def test_mail_arrives_in_posting_order():
    db = Community()
    db.add(Recorder("p", posts=lambda now: [("A", 1.0), ("B", 2.0), ("A", 3.0)]))
    r = db.add(Recorder("r", subscribe=("A", "B")))
    db.run_until(1.0)
    assert [(n, v) for _, n, v, _, _ in r.mail] == [("A", 1.0), ("B", 2.0), ("A", 3.0)]


def test_variables_are_doubles_or_strings_and_keep_their_type():
    db = Community()
    db.post("V", 1.0)
    assert db.get("V").kind == "double"
    with pytest.raises(InternalError):
        db.post("V", "now a string")
    with pytest.raises(InternalError):
        db.post("W", True)
    with pytest.raises(InternalError):
        db.post("W", float("nan"))


def test_observers_see_every_accepted_variable_in_order_and_stop_ends_the_loop():
    db = Community()
    seen = []
    db.observe(lambda v: seen.append((v.name, v.value, v.time)))

    class Stopper(App):
        def iterate(self, now):
            self.notify("T", now)
            if now >= 2.0:
                self.community.stop()

    db.add(Stopper("s"))
    db.run_until(100.0)
    assert db.time == 2.0
    assert seen == [("T", 0.0, 1.0), ("T", 1.0, 2.0)]


def test_duplicate_names_are_refused():
    db = Community()
    db.add(App("x"))
    with pytest.raises(InternalError):
        db.add(App("x"))
