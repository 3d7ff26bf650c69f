<?xml version="1.0" encoding="UTF-8"?>
<!DOCTYPE node PUBLIC "-//freedesktop//DTD D-BUS Object Introspection 1.0//EN"
 "http://www.freedesktop.org/standards/dbus/1.0/introspect.dtd">
<!--
  org.magcald.Sensor1 — one magnetometer, at /org/magcald/Magcald1/sensors/<name> on org.magcald.Magcald1.

  Frames: "sensor frame" is the chip's own axes; "platform frame" is x forward, y right, z down, reached
  through the sensor's configured mounting rotation. Units: µT for fields, degrees for angles.
  Sentinels: NaN for a double that is not known, (NaN, NaN, NaN) for an unknown vector, "" for an unknown
  string. Headings are degrees [0, 360) clockwise from magnetic north.

  The calibration properties (Bias, Correction, Sigma, CalibrationAge) describe the calibration IN FORCE. A sweep's result that waits for AcceptCalibration is in PendingResult.
  Errors and authorization: see org.magcald.Manager1.xml.
-->
<node>
  <interface name="org.magcald.Sensor1">

    <!-- Forget the calibration in force: the sensor goes back to the identity calibration ("uncalibrated").
         The stored file is kept in the history (Rollback 1 restores it). Errors: StorageFailed, AccessDenied. -->
    <method name="ResetCalibration"/>

    <!-- The sensor's calibration file as stored in the state directory (magcald's JSON document): the
         calibration in force ("current", absent after a reset) and the earlier ones ("history", newest first),
         each with its provenance (time, location, model, Hm, samples, verdict, quality, software version,
         sensor identity). This is also what `magcalctl export` writes. Errors: StorageFailed. -->
    <method name="History">
      <arg type="s" name="json" direction="out"/>
    </method>

    <!-- Put history entry n (1 = the newest entry of History's "history", the previous calibration) back in
         force; the calibration in force takes its place in the history. Errors: InvalidArgument (n = 0 or no such
         entry; the message says how many there are), StorageFailed (also when the sensor's file cannot be trusted:
         see FaultReason), AccessDenied. -->
    <method name="Rollback">
      <arg type="u" name="n" direction="in"/>
    </method>

    <!-- The raw samples the last finished calibration sweep of this daemon run fitted for this sensor, for the
         calibration report (magcalctl report): one (t, x, y, z) per sample, t in seconds since the sweep started,
         x, y, z raw µT in the sensor frame (after the sweep's minimum-spacing filter, at most [calibration]
         max_samples). Kept in memory until the next sweep starts; not stored, so empty after a restart.
         Open to every client. Errors: NotRunning (no finished sweep of this run included the sensor). -->
    <method name="GetSweepSamples">
      <arg type="a(dddd)" name="samples" direction="out"/>
    </method>

    <!-- Configured name (the last element of the object path). -->
    <property name="Name" type="s" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="const"/>
    </property>

    <!-- "ok" (reading, calibrated), "uncalibrated" (reading, identity calibration), "calibrating" (in a running
         sweep), "faulted" (reads fail; retried with backoff, see FaultReason), "disabled" (enabled = false). -->
    <property name="State" type="s" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Why the sensor is faulted (the last error, a short sentence, e.g. "no acknowledge from 0x1e"), or a
         storage problem with its calibration file (corrupt and moved aside, made for another chip/bus/gain, or a
         file that is not trusted and so not read: a symbolic link, not a regular file, owned by another user or
         writable by others), or, for a sensor that reads, a scale warning: its field norm was off from the
         reference field (FieldNorm) by more than 2× over a 5-s window ("field norm at most 0.38 µT ..., 145× below
         the reference field 55.1 µT: a units or scale error"), which no iron explains; "" otherwise. -->
    <property name="FaultReason" type="s" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Where the chip is, from config: "/dev/i2c-1 mux 0x70 ch 0 addr 0x1e". -->
    <property name="Device" type="s" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Latest calibrated field, µT, platform frame (calibration and mounting applied); NaN vector when there
         is no valid sample yet. Updated at most a few times per second. -->
    <property name="Field" type="(ddd)" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Latest raw field, µT, sensor frame (counts / gain, nothing else applied); NaN vector when none. -->
    <property name="RawField" type="(ddd)" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- This sensor's magnetic heading, degrees [0, 360); NaN when unknown. -->
    <property name="Heading" type="d" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- True when this sensor's latest sample departs from the reference field more than its noise explains. -->
    <property name="Disturbed" type="b" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Whether the sensor can be trusted at run time (State says whether it reads): "ok" (it agrees with the
         others), "inconsistent" (its calibrated, platform-frame field disagrees with the robust consensus of the
         other sensors beyond the limits its own uncertainty and theirs give, for 1 s of consecutive cycles; it is
         left out of the array heading until it agrees again for 3 s, then "ok"), "drifting" (reserved: its
         calibration no longer fits its own samples, from the in-use monitoring), or "unknown" (disabled,
         faulted (State says why: a fault takes precedence), uncalibrated, or not judged yet: the check needs
         at least 3 calibrated sensors reading, and more than 16 sensors are not checked). The judgement
         holds while the chips idle (nobody streams); a new calibration, mounting or alignment of the sensor
         forgets it ("unknown" until the next judged cycle). -->
    <property name="Health" type="s" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- The disagreement behind Health, against the consensus of the other sensors (this one left out):
         [angle in degrees between the two field vectors, |field| − |consensus| in µT]; [NaN, NaN] when unknown
         (Health "unknown", or no fresh sample). Updated at most a few times per second, like Field. -->
    <property name="Disagreement" type="ad" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- The in-use monitor's estimate of how far the hard iron moved since the calibration in force, µT,
         sensor frame (x, y, z): the centre of the recent calibrated samples' sphere mapped back through the
         soft iron. (NaN, NaN, NaN) when unknown (uncalibrated, or the recent motion covers too few
         directions). Updated once a second. -->
    <property name="Drift" type="ad" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- The hard-iron bias learned in use, µT, sensor frame: Bias + Drift while Health is "drifting" and
         the recent samples fit one sphere well; (NaN, NaN, NaN) otherwise and with [calibration]
         learn = "off". With learn = "suggest" Manager1.AcceptLearned stores it; with "apply" the daemon
         does by itself (Bias then takes it and this returns to NaN). -->
    <property name="LearnedBias" type="ad" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- The chip's die temperature, °C, smoothed over about 2 s (exponential, time constant 2 s); NaN for
         chips without a thermometer (HMC5843, HMC5883L, IIO sensors) and when there is no fresh sample (like
         Field). HMC5983: absolute (TEMP_OUT, datasheet scale, read once a second). QMC5883L: relative, its
         TOUT/100 with the chip's uncalibrated offset taken as 0, so it differs from the true temperature by a
         constant of the chip (differences, which the temperature coefficients need, are right). Announced in
         0.1 °C steps. -->
    <property name="Temperature" type="d" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- The bias temperature coefficients c, µT/°C per axis, sensor frame (x, y, z): fitted from the stored
         calibrations (the one in force and its history; sweeps and learned ones) made for this chip at known
         temperatures at least 10 °C apart (a weighted least-squares line per axis). In use the calibrated output
         takes the bias b(T) = Bias + c·(T − T_cal), T_cal the temperature of the calibration in force and T
         Temperature. (NaN, NaN, NaN) when not determined (no thermometer, fewer than two such calibrations,
         they span less than 10 °C, or the calibration in force has no temperature: an import): the bias is then
         Bias at every temperature. -->
    <property name="TemperatureCoefficients" type="ad" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Interference from current of the calibration in force (mode "interference"), µT per ampere of
         Manager1.SetLoad, sensor frame (x, y, z): the hard-iron change per unit load k, so in use
         h = Correction · (raw − (Bias + Interference · current_a)). (NaN, NaN, NaN) when the calibration has
         none (no load term is applied), as Drift's unknown; zeros mean measured and none found. -->
    <property name="Interference" type="ad" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Hard-iron bias b of the calibration in force, µT, sensor frame: 3 values (x, y, z); zeros when
         uncalibrated. h = Correction · (raw − Bias), the bias moved to the temperature now when
         TemperatureCoefficients are known (b(T) = Bias + c·(T − T_cal)) and by the load when the calibration
         has an Interference term (Bias is the bias at zero load). -->
    <property name="Bias" type="ad" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Correction matrix A⁻¹ of the calibration in force, 9 values, row-major; identity when uncalibrated. -->
    <property name="Correction" type="ad" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Estimated per-axis noise σ̂ of the calibration in force, µT; NaN when uncalibrated. -->
    <property name="Sigma" type="d" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Sphere coverage, 0..1 (fraction of the geodesic cells holding a sample): during a sweep the running
         coverage of this sensor, otherwise the coverage of the calibration in force (0 when uncalibrated). -->
    <property name="Coverage" type="d" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Directions still lacking samples in the running sweep, as hints for a person, e.g. "up", "down",
         "north-east level", "upside down"; empty when none or no sweep runs. -->
    <property name="MissingDirections" type="as" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Verdict of the last sweep result of this sensor, else of the calibration in force: "good", "poor",
         "rejected" (a rejected result is never in force), or "" when there is none. -->
    <property name="Verdict" type="s" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Machine-readable reasons behind Verdict, e.g. "poor_coverage", "noise_too_high"; empty when none. -->
    <property name="Reasons" type="as" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Age of the calibration in force, seconds since it was accepted; NaN when uncalibrated. -->
    <property name="CalibrationAge" type="d" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Rotation of this sensor relative to the array found by the last multi-sensor sweep (inter-sensor
         alignment, on top of the configured mounting), degrees; NaN when not estimated. -->
    <property name="AlignmentAngle" type="d" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- The mounting this sensor really has, when the last finished sweep of this daemon run (sphere mode,
         several sensors) found its configured mounting grossly wrong (AlignmentAngle above 10°): the 9 entries,
         row-major, of the rotation sensor → platform that its configuration's `mounting` should be. It is the
         best of the 24 right-angle rotations and the configured mounting turned by one of them, scored by the
         variance of the rotated field against the other sensors' consensus over the sweep, and named only when
         it fits at least 4 times better than the next (ArduPilot's rule). Empty when the configured mounting
         is right, when no rotation is clearly best (the sweep's explanations say why), before any such sweep,
         and once the configuration says this mounting (a reload). `magcalctl status` prints it as the line to
         put in the sensor's file in sensors.d, e.g. mounting = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]. -->
    <property name="MountingSuspect" type="ad" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- This sensor's result of the last finished sweep (empty dict before any sweep ended or when the sensor
         was not in it). Keys: "verdict" (s), "reasons" (as), "explanations" (as, one sentence per reason),
         "bias_uT" (ad, 3), "correction" (ad, 9, row-major A⁻¹), "sigma_uT" (d), "residual_rms_uT" (d),
         "coverage" (d, 0..1), "samples" (i), "used_samples" (i), "alignment_deg" (d, NaN when not estimated),
         "accepted" (b, whether it is now in force). -->
    <property name="PendingResult" type="a{sv}" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Mode of the calibration in force (or of the finished sweep result not yet accepted): "sphere", "level"
         or "heading"; "" when uncalibrated. -->
    <property name="CalibrationMode" type="s" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- The parameters the calibration's data determined: "bx", "by", "bz", "a_xx", "a_xy", "a_yy", "a_xz",
         "a_yz", "a_zz" (A in the sensor's level frame); the others were kept from a previous sphere
         calibration or assumed (z gain 1, z cross terms 0). Empty for a sphere calibration (all determined)
         and when uncalibrated. -->
    <property name="Determined" type="as" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- The compass deviation after calibration, (heading, deviation) in degrees every 15° of the reference
         heading (bins without data left out): compass heading − reference. Mode "heading": against the
         headings given; mode "level": against the turn's own fit (so near zero: a turn cannot see a rotation
         of the whole card, Smith's A); empty when unknown (mode "sphere"). -->
    <property name="Deviation" type="a(dd)" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Archibald Smith's coefficients A, B, C, D, E (degrees) of Deviation:
         δ(ψ) = A + B sinψ + C cosψ + D sin2ψ + E cos2ψ; empty when unknown (fewer than 5 headings). -->
    <property name="DeviationCoefficients" type="ad" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- The deviation before the calibration: the calibration in force before it (raw when none), read on the
         same headings as Deviation; for mode "level" this checks that calibration (of any mode) on the turn.
         Empty when unknown. -->
    <property name="DeviationBefore" type="a(dd)" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Smith's A–E (degrees) of DeviationBefore; empty when unknown. -->
    <property name="DeviationCoefficientsBefore" type="ad" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Configured output rate, Hz. -->
    <property name="RateHz" type="d" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Valid samples read since the daemon started. -->
    <property name="SampleCount" type="t" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Acquisition deadlines missed since start (the read came later than one period after its deadline). -->
    <property name="MissedDeadlines" type="t" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Whether the sensor's bus worker runs with a real-time priority (SCHED_FIFO, config
         acquisition.realtime_priority). False when the priority was refused (no LimitRTPRIO= or CAP_SYS_NICE)
         or not asked for: the deadlines then depend on the machine's load. Changes only when a reload changes
         [acquisition]. -->
    <property name="RealTime" type="b" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Counters since start: "errors" (all failed reads), "no_ack", "timeouts", "other_errors", "overflows",
         "not_ready", "stuck", "missed_deadlines", "late_wakeups" (of the missed deadlines, those that had
         already passed when the kernel woke the bus worker: the machine's load; the rest are the daemon's own),
         "faults" (times it became faulted), "recoveries". -->
    <property name="ErrorCounts" type="a{st}" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>
  </interface>
</node>
