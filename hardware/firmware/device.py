"""The firmware: protocol handling, three pressure loops, safety, sensor streaming.

Drive it by calling :meth:`Firmware.step` as often as possible (``run_forever`` does, and
idles through ``hal.wait_us`` until the next deadline). All timing comes from
``hal.ticks_us`` (wrap-safe), so the same code runs on a board, on the real-time simulator
and under a virtual clock in tests. Behaviour is specified in ``hardware/PROTOCOL.md``:

- every valid host frame gets one ACK or NAK (HELLO: ACK, then INFO);
- targets are clamped into ``[0, max_kpa]``; the loops clamp and slew-limit the valve command;
- a measured pressure above ``max_kpa + margin`` for ``overpressure_ticks`` control ticks,
  or a pressure sensor giving nothing, latches a fault: all channels vent and SET_PRESSURE
  is refused until RESET_FAULT succeeds;
- no valid frame from the controller for ``heartbeat_timeout_ms``: all channels vent (not
  latched) and the device has no controller until the next command;
- one controller at a time: the first host (UART source) that sends a state-changing command
  owns the device until it goes silent or disconnects; other hosts may only read (HELLO,
  HEARTBEAT, GET_STATUS) and get NAK(NOT_CONTROLLER) for commands;
- SAMPLE frames at ``sample_rate_hz`` with the time they were taken.

MicroPython-compatible: no numpy, dataclasses or ``typing``.
"""

import math

try:
    from hardware.firmware.config import FirmwareConfig
    from hardware.firmware.pressure_loop import PressureLoop
    from hardware.protocol import wire
    from hardware.protocol.framing import FrameDecoder, pack_frame
except ImportError:  # flat file layout on a board
    import wire
    from config import FirmwareConfig
    from framing import FrameDecoder, pack_frame
    from pressure_loop import PressureLoop

N_CHANNELS = 3
N_FORCE = 3
NAN = float("nan")
ALL_CHANNELS_MASK = (1 << N_CHANNELS) - 1
FORCE_FAILED_RAW = 0xFFFF


def _finite(value):
    return isinstance(value, (int, float)) and math.isfinite(value)


class Firmware:
    """Device state machine on top of a :class:`~hardware.firmware.hal.Hal`."""

    def __init__(self, hal, config=None):
        self.hal = hal
        self.cfg = config if config is not None else FirmwareConfig()
        cfg = self.cfg
        self.decoders = {0: FrameDecoder()}  # one stream decoder per host source
        self.controller = None  # source id of the host that may change the state
        self._source = 0  # source of the frame being handled (replies go back to it)
        self.target_kpa = [0.0] * N_CHANNELS
        self.setpoint_seq = 0  # host seq of the SET_PRESSURE that set the present targets
        self.setpoint_t_us = 0  # device time it did so
        self.loops = [PressureLoop(cfg) for _ in range(N_CHANNELS)]
        self.measured_kpa = [0.0] * N_CHANNELS
        self.vent_open = [True] * N_CHANNELS
        self.tx_seq = 0
        self.tx_frames = 0
        self.rx_frames = 0
        self.now_us = 0  # microseconds since boot, unbounded
        self._ticks = hal.ticks_us()
        self._control_period_us = 1000000 // cfg.control_rate_hz
        self._next_control_us = 0
        self._last_control_us = None
        self.control_overruns = 0
        self.sample_rate_hz = 0
        self._set_rate(cfg.sample_rate_hz)
        self.sample_overruns = 0
        self._overrun_flag = False
        self.latched_code = 0
        self.latched_channel = wire.CHANNEL_NONE
        self._over_count = [0] * N_CHANNELS
        self._last_host_us = None  # watchdog disarmed until the first valid host frame
        self.heartbeat_lost = False
        # (now_us at the vent, ms since the last valid host frame) of the latest watchdog vent
        self.watchdog_vent = None
        self.vent_events = []  # (now_us, reason) for every vent of all channels
        sensors = [wire.SENSOR_DISTANCE, wire.SENSOR_IMU]
        sensors.extend(wire.SENSOR_FORCE_0 + i for i in range(N_FORCE))
        self._sensor_last_ok = {s: 0 for s in sensors}
        self._sensor_failed = {s: False for s in sensors}
        for ch in range(N_CHANNELS):
            hal.set_valve(ch, 0.0)
            hal.vent(ch, True)

    @property
    def decoder(self):
        """The stream decoder of source 0 (a board's one UART)."""
        return self.decoders[0]

    @property
    def decoder_errors(self):
        return sum(d.errors for d in self.decoders.values())

    def release(self, source):
        """The host on ``source`` is gone (its port closed): it no longer controls the device."""
        if source:
            self.decoders.pop(source, None)
        if self.controller == source:
            self.controller = None

    # --- time -----------------------------------------------------------------------------
    def _advance_clock(self):
        ticks = self.hal.ticks_us()
        delta = self.hal.ticks_diff(ticks, self._ticks)
        if delta > 0:
            self.now_us += delta
            self._ticks = ticks
        return self.now_us

    def time_to_next_event_us(self):
        """Microseconds until the next control tick or sample is due (0 if overdue)."""
        due = self._next_control_us
        if self.sample_rate_hz:
            due = min(due, self._next_sample_us)
        return max(0, due - self.now_us)

    # --- main loop ------------------------------------------------------------------------
    def step(self):
        """Handle received bytes, then run the control tick and the sample if they are due."""
        now = self._advance_clock()
        for source, data in self.hal.uart_read_all():
            if data:
                decoder = self.decoders.get(source)
                if decoder is None:
                    decoder = self.decoders[source] = FrameDecoder()
                for frame in decoder.feed(data):
                    self._handle(frame, source)
        if now >= self._next_control_us:
            self._control(now)
            self._next_control_us += self._control_period_us
            if now - self._next_control_us > 10 * self._control_period_us:
                self._next_control_us = now + self._control_period_us
                self.control_overruns += 1
        if self.sample_rate_hz and now >= self._next_sample_us:
            # A late loop catches up on missed slots (each SAMPLE stamped with its slot time)
            # unless it is more than max_catchup_ms late: then the slots are skipped.
            if now - self._next_sample_us > self.cfg.max_catchup_ms * 1000:
                k = (now - self._sample_t0) * self.sample_rate_hz // 1000000
                self.sample_overruns += k - self._sample_index
                self._sample_index = k
                self._next_sample_us = self._sample_time(k)
                self._overrun_flag = True
            while self.sample_rate_hz and now >= self._next_sample_us:
                self._send_sample(self._next_sample_us)
                self._sample_index += 1
                self._next_sample_us = self._sample_time(self._sample_index)

    def run_forever(self):
        """Board entry: step, then idle until the next deadline or UART input."""
        while True:
            self.step()
            self.hal.wait_us(self.time_to_next_event_us())

    # --- sending --------------------------------------------------------------------------
    def _send(self, msg_type, values, t_us=None, to=None):
        """Frame and send; ``to`` = a source id for a reply to one host, None for all."""
        payload = wire.pack_payload(msg_type, values)
        stamp = self.now_us if t_us is None else t_us
        frame = pack_frame(wire.PROTOCOL_VERSION, msg_type, self.tx_seq, stamp, payload)
        self.tx_seq = (self.tx_seq + 1) & 0xFFFF
        self.tx_frames += 1
        if to is None:
            self.hal.uart_write(frame)
        else:
            self.hal.uart_reply(frame, to)

    def _ack(self, frame, flags=0):
        self._send(wire.ACK, (frame.seq, frame.msg_type, flags), to=self._source)

    def _nak(self, frame, reason):
        self._send(wire.NAK, (frame.seq, frame.msg_type, reason), to=self._source)

    def _fault(self, code, channel, value=NAN):
        self._send(wire.FAULT, (code, channel, value))

    def _send_info(self):
        cfg = self.cfg
        self._send(
            wire.INFO,
            (
                wire.PROTOCOL_VERSION,
                N_CHANNELS,
                N_FORCE,
                0,
                cfg.max_kpa,
                cfg.overpressure_margin_kpa,
                cfg.slew_kpa_per_s,
                self.sample_rate_hz,
                cfg.max_sample_rate_hz,
                cfg.heartbeat_timeout_ms,
                cfg.control_rate_hz,
                cfg.firmware_version,
            ),
            to=self._source,
        )

    def _status_bits(self):
        status = 0
        if self.latched_code:
            status |= wire.STATUS_FAULT_LATCHED
        if self.heartbeat_lost:
            status |= wire.STATUS_HEARTBEAT_LOST
        if self._sensor_failed[wire.SENSOR_DISTANCE]:
            status |= wire.STATUS_DISTANCE_FAILED
        if self._sensor_failed[wire.SENSOR_IMU]:
            status |= wire.STATUS_IMU_FAILED
        for i in range(N_FORCE):
            if self._sensor_failed[wire.SENSOR_FORCE_0 + i]:
                status |= wire.STATUS_FORCE_FAILED
        return status

    def _send_status(self, frame):
        control = 0
        if self.controller is not None:
            control = wire.CONTROL_YOU if self.controller == self._source else wire.CONTROL_OTHER
        values = [frame.seq, self.latched_code, self.latched_channel, self._status_bits(),
                  control, self.sample_rate_hz, self.setpoint_seq,
                  self.setpoint_t_us & 0xFFFFFFFF]
        values.extend(self.target_kpa)
        self._send(wire.STATUS, values, to=self._source)

    # --- valves ---------------------------------------------------------------------------
    def _vent_channel(self, ch):
        self.target_kpa[ch] = 0.0
        self.loops[ch].vent()
        self.hal.set_valve(ch, 0.0)
        if not self.vent_open[ch]:
            self.hal.vent(ch, True)
            self.vent_open[ch] = True

    def _vent_all(self, reason):
        for ch in range(N_CHANNELS):
            self._vent_channel(ch)
        self.vent_events.append((self.now_us, reason))
        if len(self.vent_events) > 32:  # bounded: a board has little RAM
            self.vent_events.pop(0)

    def _regulate(self, ch, target_kpa):
        if self.vent_open[ch]:
            self.hal.vent(ch, False)
            self.vent_open[ch] = False
        self.loops[ch].set_target(target_kpa, self.measured_kpa[ch])

    # --- safety ---------------------------------------------------------------------------
    def _latch(self, code, channel, value):
        if self.latched_code:
            return
        self.latched_code = code
        self.latched_channel = channel
        self._vent_all(code)
        self._fault(code, channel, value)

    def _control(self, now):
        cfg = self.cfg
        last = self._last_control_us
        dt_s = (now - last) / 1e6 if last is not None else 0.0
        dt_s = min(dt_s, 10 * self._control_period_us / 1e6)
        self._last_control_us = now
        limit = cfg.max_kpa + cfg.overpressure_margin_kpa
        for ch in range(N_CHANNELS):
            p = self.hal.read_pressure_kpa(ch)
            if not _finite(p):
                self.measured_kpa[ch] = NAN
                self._latch(wire.FAULT_SENSOR_FAILED, wire.SENSOR_PRESSURE_0 + ch, NAN)
                continue
            self.measured_kpa[ch] = p
            if p > limit:
                self._over_count[ch] += 1
                if self._over_count[ch] >= cfg.overpressure_ticks:
                    self._latch(wire.FAULT_OVER_PRESSURE, ch, p)
            else:
                self._over_count[ch] = 0
        if (
            self._last_host_us is not None
            and not self.heartbeat_lost
            and now - self._last_host_us >= cfg.heartbeat_timeout_ms * 1000
        ):
            self.heartbeat_lost = True
            self.controller = None  # a silent controller gives the device up
            self._vent_all(wire.FAULT_HEARTBEAT_LOST)
            elapsed_ms = (now - self._last_host_us) / 1000.0
            self.watchdog_vent = (now, elapsed_ms)
            self._fault(wire.FAULT_HEARTBEAT_LOST, wire.CHANNEL_NONE, elapsed_ms)
        for ch in range(N_CHANNELS):
            loop = self.loops[ch]
            if not loop.vented:
                self.hal.set_valve(ch, loop.update(self.measured_kpa[ch], dt_s))

    # --- receiving ------------------------------------------------------------------------
    def _host_alive(self):
        self._last_host_us = self.now_us
        if self.heartbeat_lost:
            self.heartbeat_lost = False
            self._fault(wire.FAULT_CLEARED, wire.CHANNEL_NONE, wire.FAULT_HEARTBEAT_LOST)

    def _handle(self, frame, source=0):
        self.rx_frames += 1
        self._source = source
        # Only the controller's frames keep the watchdog from venting (a monitor must not
        # keep a dead controller's pressure up); with no controller, any host's do.
        if self.controller is None or self.controller == source:
            self._host_alive()
        if frame.version != wire.PROTOCOL_VERSION:
            self._nak(frame, wire.NAK_BAD_VERSION)
            if frame.msg_type == wire.HELLO:
                self._send_info()
            return
        msg_type = frame.msg_type
        if msg_type not in wire.HOST_TYPES:
            self._nak(frame, wire.NAK_UNKNOWN_TYPE)
            return
        try:
            values = wire.unpack_payload(msg_type, frame.payload)
        except ValueError:
            self._nak(frame, wire.NAK_BAD_LENGTH)
            return
        if msg_type in wire.CONTROL_TYPES:
            if self.controller is None:
                self.controller = source
            elif self.controller != source:
                self._nak(frame, wire.NAK_NOT_CONTROLLER)
                return
        if msg_type == wire.HELLO:
            self._ack(frame)
            self._send_info()
        elif msg_type == wire.GET_STATUS:
            self._ack(frame)
            self._send_status(frame)
        elif msg_type == wire.SET_PRESSURE:
            self._on_set_pressure(frame, values)
        elif msg_type == wire.VENT:
            mask = values[0]
            if mask == 0 or mask & ~ALL_CHANNELS_MASK:
                self._nak(frame, wire.NAK_BAD_VALUE)
                return
            for ch in range(N_CHANNELS):
                if mask & (1 << ch):
                    self._vent_channel(ch)
            self._ack(frame)
        elif msg_type == wire.RESET_FAULT:
            self._on_reset_fault(frame)
        elif msg_type == wire.HEARTBEAT:
            self._ack(frame)
        elif msg_type == wire.SET_RATE:
            rate = values[0]
            if rate > self.cfg.max_sample_rate_hz:
                self._nak(frame, wire.NAK_BAD_VALUE)
                return
            self._set_rate(rate)
            self._ack(frame)

    def _on_set_pressure(self, frame, targets):
        for value in targets:
            if not _finite(value):
                self._nak(frame, wire.NAK_BAD_VALUE)
                return
        if self.latched_code:
            self._nak(frame, wire.NAK_FAULT_LATCHED)
            return
        flags = 0
        clamped = []
        for ch in range(N_CHANNELS):
            value = targets[ch]
            c = min(max(value, 0.0), self.cfg.max_kpa)
            if c != value:
                flags |= wire.ACK_CLAMPED
            clamped.append(c)
        # A repeated command (its first ACK was lost) changes nothing, so the set-point keeps
        # the time it was first applied: the host times the point from STATUS.setpoint_t_us.
        vented = False
        for ch in range(N_CHANNELS):
            vented = vented or self.vent_open[ch] or self.loops[ch].vented
        if clamped == self.target_kpa and not vented:
            flags |= wire.ACK_UNCHANGED
        else:
            self.target_kpa = clamped
            self.setpoint_seq = frame.seq
            self.setpoint_t_us = self.now_us
        for ch in range(N_CHANNELS):
            self._regulate(ch, clamped[ch])
        self._ack(frame, flags)

    def _on_reset_fault(self, frame):
        if not self.latched_code:
            self._ack(frame)
            return
        for ch in range(N_CHANNELS):
            p = self.hal.read_pressure_kpa(ch)
            if not _finite(p) or p > self.cfg.max_kpa:
                self._nak(frame, wire.NAK_FAULT_PERSISTS)
                return
        code, channel = self.latched_code, self.latched_channel
        self.latched_code = 0
        self.latched_channel = wire.CHANNEL_NONE
        self._over_count = [0] * N_CHANNELS
        self._ack(frame)
        self._fault(wire.FAULT_CLEARED, channel, code)

    def _set_rate(self, rate_hz):
        self.sample_rate_hz = rate_hz
        self._sample_t0 = self.now_us
        self._sample_index = 0
        self._next_sample_us = self.now_us

    def _sample_time(self, index):
        return self._sample_t0 + index * 1000000 // self.sample_rate_hz

    # --- sensors --------------------------------------------------------------------------
    def _sensor_seen(self, sensor, ok, timeout_ms):
        if ok:
            self._sensor_last_ok[sensor] = self.now_us
            if self._sensor_failed[sensor]:
                self._sensor_failed[sensor] = False
                self._fault(wire.FAULT_CLEARED, sensor, wire.FAULT_SENSOR_FAILED)
        elif (
            not self._sensor_failed[sensor]
            and self.now_us - self._sensor_last_ok[sensor] >= timeout_ms * 1000
        ):
            self._sensor_failed[sensor] = True
            self._fault(wire.FAULT_SENSOR_FAILED, sensor, NAN)

    def _send_sample(self, slot_us):
        hal = self.hal
        cfg = self.cfg
        distance = hal.read_distance_mm()
        distance_ok = _finite(distance) and distance >= 0
        self._sensor_seen(wire.SENSOR_DISTANCE, distance_ok, cfg.distance_timeout_ms)
        imu = hal.read_imu()
        imu_ok = imu is not None
        self._sensor_seen(wire.SENSOR_IMU, imu_ok, cfg.sensor_timeout_ms)
        values = list(self.measured_kpa)
        values.append(distance if distance_ok else NAN)
        if imu_ok:
            values.extend(imu[0])
            values.extend(imu[1])
        else:
            values.extend((NAN,) * 6)
        for i in range(N_FORCE):
            raw = hal.read_force_raw(i)
            ok = isinstance(raw, int) and 0 <= raw < FORCE_FAILED_RAW
            self._sensor_seen(wire.SENSOR_FORCE_0 + i, ok, cfg.sensor_timeout_ms)
            values.append(raw if ok else FORCE_FAILED_RAW)
        valve_bits = 0
        for ch in range(N_CHANNELS):
            if self.loops[ch].command_kpa > 0.0:
                valve_bits |= 1 << (wire.VALVE_INLET_BIT + ch)
            if self.vent_open[ch]:
                valve_bits |= 1 << (wire.VALVE_VENT_BIT + ch)
        status = self._status_bits()
        if self._overrun_flag:
            status |= wire.STATUS_OVERRUN
            self._overrun_flag = False
        values.append(valve_bits)
        values.append(status)
        self._send(wire.SAMPLE, values, slot_us)
