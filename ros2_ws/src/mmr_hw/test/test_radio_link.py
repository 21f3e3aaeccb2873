# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The twin's radio air (mmr_hw.emulators.radio_link) and the base radio behind it: rate,
latency, loss, and frames that reach a board only once they have crossed the air."""

import pytest

from mmr_hw import payload as pl
from mmr_hw import xbee
from mmr_hw.emulators.base_board import BaseRadio
from mmr_hw.emulators.radio_link import RadioLink

ADDR = 0x0013A20040000001


def test_frames_queue_on_the_shared_channel_and_arrive_after_the_latency():
    link = RadioLink(throughput=8000.0, latency=0.01)  # 1 ms per byte
    for k in range(3):
        assert link.send(0.0, 10, k)
    assert link.next_arrival() == pytest.approx(0.02)  # 10 ms on the air + 10 ms latency
    assert link.due(0.0199) == []
    assert link.due(0.0201) == [0]
    assert link.due(0.0399) == [1]  # waited for the first frame's air time
    assert link.due(1.0) == [2]
    st = link.stats
    assert (st.frames, st.payload_bytes, st.lost) == (3, 30, 0)
    assert st.busy == pytest.approx(0.03)
    assert st.delays == pytest.approx([0.02, 0.03, 0.04])
    # An idle channel: the next frame goes out at once.
    link.send(5.0, 8, 'x')
    assert link.next_arrival() == pytest.approx(5.018)


def test_loss_drops_that_share_of_frames_reproducibly():
    lost = []
    for _ in range(2):
        link = RadioLink(loss=0.2, seed=3)
        sent = [link.send(0.01 * k, 12, k) for k in range(2000)]
        lost.append([k for k, ok in enumerate(sent) if not ok])
    assert lost[0] == lost[1]
    assert 0.17 < len(lost[0]) / 2000 < 0.23
    assert link.stats.lost == len(lost[0])


@pytest.mark.parametrize(
    ('kw', 'message'),
    [
        ({'throughput': 0.0}, 'throughput'),
        ({'latency': -0.001}, 'latency'),
        ({'loss': 1.5}, 'loss'),
    ],
)
def test_bad_link_parameters_are_refused(kw, message):
    with pytest.raises(ValueError, match=message):
        RadioLink(**kw)


def test_a_wheel_command_crosses_the_air_and_its_telemetry_comes_back_across_it():
    link = RadioLink(latency=0.01)
    radio = BaseRadio([ADDR], escaped=True, link=link)
    board = radio.boards[ADDR]
    cmd = pl.encode(pl.WheelCommand(7, True, 1.5, -1.5))
    assert radio.on_bytes(xbee.transmit_request(0, ADDR, cmd, escaped=True), 0.0) == b''
    assert board.commands == []  # still on the air
    air = 8.0 * len(cmd) / link.throughput
    assert radio.arrived(air + 0.0099) == b''
    assert radio.arrived(air + 0.0101) == b''  # delivered; the telemetry is on the air now
    assert [c.seq for c in board.commands] == [7]
    # Its age at the board: from the host port to the delivery (air time + latency + the
    # 0.1 ms this call came after its arrival).
    assert radio.command_ages == [pytest.approx(air + 0.0101)]
    tel_air = 8.0 * pl.SIZE[pl.TELEMETRY] / link.throughput
    t_back = air + 0.0101 + tel_air + 0.01
    assert radio.arrived(t_back - 0.0002) == b''
    frames = radio.arrived(t_back + 0.0001)
    pkts = xbee.Deframer(True).feed(frames)
    assert len(pkts) == 1
    tel = pl.decode(bytes(pkts[0].rf_data))
    assert isinstance(tel, pl.Telemetry) and tel.cmd_seq == 7
    # A heartbeat is no wheel command: no age.
    hb = pl.encode(pl.Heartbeat(8, 123))
    radio.on_bytes(xbee.transmit_request(0, ADDR, hb, escaped=True), 1.0)
    radio.arrived(2.0)
    assert len(radio.command_ages) == 1


def test_without_a_link_the_radio_answers_at_once():
    radio = BaseRadio([ADDR], escaped=True)
    cmd = pl.encode(pl.WheelCommand(1, True, 0.0, 0.0))
    out = radio.on_bytes(xbee.transmit_request(0, ADDR, cmd, escaped=True), 0.0)
    assert len(xbee.Deframer(True).feed(out)) == 1
