"""conftest.LONG_FIRST names tests that exist: a renamed test would silently drop back to its place in the order."""

from conftest import LONG_FIRST


def test_every_long_test_sent_first_is_collected(request):
    collected = {item.nodeid for item in request.session.items}
    if len(collected) < 1000:   # a selection of the suite, not the whole of it
        return
    assert [name for name in LONG_FIRST if name not in collected] == []
