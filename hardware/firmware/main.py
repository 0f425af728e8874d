"""Board entry point: copy onto a MicroPython board as ``main.py`` with the package tree
``hardware/__init__.py``, ``hardware/protocol/{__init__,crc,framing,wire}.py`` and
``hardware/firmware/{__init__,config,device,hal,pressure_loop}.py``.

``BoardHal`` is a sketch for an RP2040-class board (pin numbers are placeholders, sensors:
analog pressure transducers 0.5-4.5 V, HC-SR04 ultrasonic, MPU-6050 IMU on I2C, FSRs on an
external 12-bit ADC read by ``read_force_adc``). It has NOT run on hardware: the logic it
drives (``Firmware``) is what the test-suite exercises through the simulator's HAL.
"""

import time

try:
    import machine
except ImportError:  # imported on CPython (docs, lint): the board classes are unusable there
    machine = None

try:
    from hardware.firmware.config import FirmwareConfig
    from hardware.firmware.device import Firmware
    from hardware.firmware.hal import Hal
except ImportError:  # flat file layout on a board
    from config import FirmwareConfig
    from device import Firmware
    from hal import Hal

PRESSURE_ADC_PINS = (26, 27, 28)
VALVE_PWM_PINS = (2, 3, 4)
VENT_PINS = (5, 6, 7)
TRIG_PIN, ECHO_PIN = 8, 9
SENSOR_FULL_SCALE_KPA = 100.0
SPEED_OF_SOUND_MM_PER_US = 0.343


class BoardHal(Hal):
    """HAL on real pins (placeholders; adapt to the wiring)."""

    def __init__(self):
        self.adc = [machine.ADC(machine.Pin(p)) for p in PRESSURE_ADC_PINS]
        self.pwm = [machine.PWM(machine.Pin(p)) for p in VALVE_PWM_PINS]
        for pwm in self.pwm:
            pwm.freq(2000)
            pwm.duty_u16(0)
        self.vents = [machine.Pin(p, machine.Pin.OUT, value=1) for p in VENT_PINS]
        self.trig = machine.Pin(TRIG_PIN, machine.Pin.OUT, value=0)
        self.echo = machine.Pin(ECHO_PIN, machine.Pin.IN)
        self.uart = machine.UART(0, baudrate=921600, rxbuf=1024, txbuf=4096)
        self.i2c = machine.I2C(0)
        self.i2c.writeto_mem(0x68, 0x6B, b"\x00")  # wake the MPU-6050
        self.ticks_period = 1 << 30

    def ticks_us(self):
        return time.ticks_us()

    def ticks_diff(self, new, old):
        return time.ticks_diff(new, old)

    def read_pressure_kpa(self, ch):
        volts = self.adc[ch].read_u16() * 3.3 / 65535 * 1.5  # 5 V sensor through a divider
        if volts < 0.2 or volts > 4.8:  # open or shorted sensor
            return None
        return (volts - 0.5) / 4.0 * SENSOR_FULL_SCALE_KPA

    def set_valve(self, ch, duty):
        self.pwm[ch].duty_u16(int(min(max(duty, 0.0), 1.0) * 65535))

    def vent(self, ch, opened=True):
        self.vents[ch].value(1 if opened else 0)

    def read_distance_mm(self):
        self.trig.value(1)
        time.sleep_us(10)
        self.trig.value(0)
        echo_us = machine.time_pulse_us(self.echo, 1, 30000)
        if echo_us < 0:
            return None
        return echo_us * SPEED_OF_SOUND_MM_PER_US / 2

    def read_imu(self):
        try:
            raw = self.i2c.readfrom_mem(0x68, 0x3B, 14)
        except OSError:
            return None

        def s16(i):
            v = (raw[i] << 8) | raw[i + 1]
            return v - 65536 if v & 0x8000 else v

        accel = tuple(s16(i) / 16384.0 * 9.80665 for i in (0, 2, 4))
        gyro = tuple(s16(i) / 131.0 for i in (8, 10, 12))
        return gyro, accel

    def read_force_raw(self, i):
        return read_force_adc(i)

    def uart_read(self):
        n = self.uart.any()
        return self.uart.read(n) if n else b""

    def uart_write(self, data):
        self.uart.write(data)

    def wait_us(self, timeout_us):
        if timeout_us > 50:
            time.sleep_us(min(timeout_us, 500))


def read_force_adc(i):
    """Placeholder for the external ADC of the thin-film force sensors (returns None)."""
    return None


def main():
    Firmware(BoardHal(), FirmwareConfig()).run_forever()


if __name__ == "__main__" and machine is not None:
    main()
