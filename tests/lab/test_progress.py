"""navmem_lab.progress: lines and tqdm bars on stderr; bars only on a terminal, nothing with quiet."""
import io

import navmem_lab as lab


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_on_a_terminal_a_bar_shows_the_count_and_an_eta_and_lines_go_above_it():
    tty = Terminal()
    say = lab.Progress(file=tty)
    assert say.bars and repr(say) == "Progress(bars)"
    with lab.progress_bar(say, 5, "behaviours", "behaviour") as bar:
        for k in range(3):
            bar.step(f"behaviour {k} learned")
        say("a line above the bar")
    out = tty.getvalue()
    assert "behaviours:" in out and "3/5" in out and "<" in out       # tqdm's elapsed<remaining
    assert "behaviour 2 learned" in out and "a line above the bar" in out


def test_without_a_terminal_only_lines_with_their_counts_and_quiet_is_silent():
    log = io.StringIO()
    say = lab.Progress(file=log)
    assert not say.bars
    with lab.progress_bar(say, 4, "memory sweep", "run") as bar:
        bar.step("cross_corridor seed 0: success 0.90")
        bar.step()
    lines = log.getvalue().splitlines()
    assert len(lines) == 2 and lines[0].endswith("memory sweep 1/4: cross_corridor seed 0: success 0.90")
    assert lines[1].endswith("memory sweep: 2/4") and "\r" not in log.getvalue()
    quiet = io.StringIO()
    q = lab.Progress(quiet=True, file=quiet)
    q("nothing")
    with lab.progress_bar(q, 3, "x") as bar:
        bar.step("nothing either")
    assert quiet.getvalue() == ""


def test_a_plain_callable_hears_each_message_and_a_tenth_of_the_silent_steps():
    heard = []
    bar = lab.progress_bar(heard.append, 100, "soak: physics")
    for _ in range(100):
        bar.step()
    assert heard == [f"soak: physics: {k}/100" for k in range(10, 101, 10)]
    bar = lab.progress_bar(None, 3, "nobody")          # None: nothing, no error
    bar.count(2, total=4)
    assert bar.n == 2


def test_count_follows_a_done_total_callback():
    heard = []
    with lab.progress_bar(heard.append, 0, "training views") as bar:
        for done in (500, 1000, 1200):
            bar.count(done, 1200)
    assert heard[-1] == "training views: 1200/1200" and bar.n == 1200
