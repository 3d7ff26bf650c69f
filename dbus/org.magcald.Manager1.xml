<?xml version="1.0" encoding="UTF-8"?>
<!DOCTYPE node PUBLIC "-//freedesktop//DTD D-BUS Object Introspection 1.0//EN"
 "http://www.freedesktop.org/standards/dbus/1.0/introspect.dtd">
<!--
  org.magcald.Manager1 — the magcald daemon's manager object.

  Bus name:  org.magcald.Magcald1 (system bus by default)
  Object:    /org/magcald/Magcald1, which also implements org.freedesktop.DBus.ObjectManager
             (GetManagedObjects lists every sensor object with its org.magcald.Sensor1 properties).
  Sensors:   /org/magcald/Magcald1/sensors/<name>, interface org.magcald.Sensor1 (see org.magcald.Sensor1.xml).

  Frames and conventions
    Platform frame: x forward, y right, z down. Headings are degrees in [0, 360), clockwise from north
    seen from above (0 = north, 90 = east). Magnetic heading is relative to magnetic north; true heading
    adds the declination (east positive).
    Sentinels: a heading or accuracy that is not known is NaN (never 0). A vector that is not known is
    (NaN, NaN, NaN). An unknown or not-configured double is NaN unless stated otherwise.

  Authorization
    Reading properties, ClaimStream/ReleaseStream and the Samples signal are open to every client.
    Methods that change state (StartCalibration, CancelCalibration, AcceptCalibration,
    ForceAcceptCalibration, AcceptLearned, ImportCalibration, SetAttitude, SetCourseReference, SetLoad, and
    Sensor1.ResetCalibration/Rollback) are
    allowed for uid 0 and for members of the configured control group ([daemon] control_group,
    default "magcal"), checked from the caller's credentials by the daemon (and by the system bus
    policy); everyone else gets org.freedesktop.DBus.Error.AccessDenied.

  Errors (each with a message a person can act on)
    org.magcald.Error.UnknownSensor    a sensor name that is not configured
    org.magcald.Error.AlreadyRunning   a calibration sweep is already running
    org.magcald.Error.NotRunning       no calibration sweep is running, no result is waiting, or no stream claim
    org.magcald.Error.InvalidArgument  NaN/inf, wrong-length arrays, empty or duplicate names, out of range,
                                       longer than a limit (the message names the limit; the table of
                                       limits is in RELIABILITY.md: names 32 bytes, 256 names per list,
                                       ImportCalibration source 1024 bytes)
    org.magcald.Error.NotAllowed       the request is valid but the state forbids it (e.g. accepting a
                                       rejected result, calibrating a disabled sensor)
    org.magcald.Error.StorageFailed    the calibration could not be written to the state directory
    org.magcald.Error.Failed           anything else (an internal error; the message says what)
    org.freedesktop.DBus.Error.AccessDenied  caller is neither root nor in the control group
-->
<node name="/org/magcald/Magcald1">
  <interface name="org.magcald.Manager1">

    <!-- Start a calibration sweep. sensors: names of the sensors to calibrate; empty = every enabled sensor.
         Samples then stream into each sensor's moment accumulator; watch CalibrationProgress and each sensor's
         Coverage / MissingDirections. The sweep ends by itself when every selected sensor has the coverage and
         samples it needs, or fails after [calibration] timeout_s.
         Errors: AlreadyRunning, UnknownSensor, InvalidArgument (duplicate or empty names),
         NotAllowed (a selected sensor is disabled), AccessDenied. -->
    <method name="StartCalibration">
      <arg type="as" name="sensors" direction="in"/>
    </method>

    <!-- Start a calibration in a mode. sensors: as StartCalibration. options (every key optional):
           "mode" (s): "sphere" (the full sweep, the default; StartCalibration means this), "level" (one or
                  more slow full turns about the vertical, level or at the tilt given with SetAttitude; ends by
                  itself once the heading circle is covered: a full turn with no gap over 30°), "heading"
                  (the platform held still at headings the user knows; see NextHeading), or "interference"
                  (the load varied while the platform is still or turns slowly, each change told with SetLoad:
                  fits per sensor the hard-iron change per ampere, Sensor1.Interference, against the calibration
                  in force, which every selected sensor must have (NotAllowed otherwise). Samples within 0.1 s
                  before and 0.3 s after a step of the load are left out. Ends by itself once 10 s of samples
                  give the load term to 0.1 µT over the load range on every axis; AcceptCalibration ends it
                  earlier (NotAllowed while the load has not changed). Accepting stores the calibration in
                  force unchanged with the interference term added: a later sphere, level, heading or imported
                  calibration has none until this mode runs again; a learned one keeps it);
           "heading_deg" (d, mode "heading"): the heading held now (true when [location] gives a declination,
                  else magnetic); AcceptCalibration records it unless NextHeading recorded a hold first;
           "timeout_s" (u, 1 to 86400): instead of [calibration] timeout_s, in the configuration's range (a day
                  at most).
         A level result determines the horizontal hard and soft iron and (from the model's vertical field) the
         z offset; a previous sphere calibration's z terms are kept. Each sensor's Determined names what the
         data determined.
         Errors: InvalidArgument (an unknown key, a wrong type, an unknown mode, heading_deg outside mode
         "heading", timeout_s 0 or above 86400, mode "heading" without a model field), and those of StartCalibration. -->
    <method name="StartCalibrationWithOptions">
      <arg type="as" name="sensors" direction="in"/>
      <arg type="a{sv}" name="options" direction="in"/>
    </method>

    <!-- Mode "heading": records the current still period (the last 64 samples) of every sensor as a hold at
         heading_deg (degrees, true or magnetic as for "heading_deg"), then collects the next hold. After the
         last hold, AcceptCalibration fits the holds and applies the result. One hold gives the bias; two or
         more far apart (≥ 60°) the horizontal soft iron too.
         Errors: NotRunning (no calibration collecting), NotAllowed (another mode; too few samples yet; the
         platform is not still), InvalidArgument (not finite), AccessDenied. -->
    <method name="NextHeading">
      <arg type="d" name="heading_deg" direction="in"/>
    </method>

    <!-- Cancel the running sweep; every sensor keeps the calibration in force before it.
         Errors: NotRunning, AccessDenied. -->
    <method name="CancelCalibration"/>

    <!-- Apply and store the sweep results of these sensors (empty = every sensor whose result is good).
         Only a "good" result is accepted here; use ForceAcceptCalibration for a "poor" one. A rejected result is
         never applied. The previous calibration stays in force (and in the history) until this call succeeds.
         Either every named result is acceptable and all are stored, or nothing changes: the files are one store
         transaction (every new file written beside the old one first, then all put in place, or all rolled back).
         A result is accepted once; empty = every result of the sweep not accepted yet. A result cannot be accepted
         when the sensor's chip, bus position or gain changed (a reload) since the sweep started.
         Errors: UnknownSensor, InvalidArgument (a sensor that was not in the sweep; duplicate or empty names),
         NotRunning (no finished sweep, it is still collecting, or the result is already accepted), NotAllowed
         (poor or rejected, or measured under another chip/bus/gain configuration), StorageFailed (nothing was
         stored), AccessDenied. -->
    <method name="AcceptCalibration">
      <arg type="as" name="sensors" direction="in"/>
    </method>

    <!-- Like AcceptCalibration but also applies "poor" results (never "rejected" ones). -->
    <method name="ForceAcceptCalibration">
      <arg type="as" name="sensors" direction="in"/>
    </method>

    <!-- With [calibration] learn = "suggest": store the hard iron learned in use (Sensor1.LearnedBias) of these
         sensors (empty = every sensor that has one) as their calibration in force: the same Correction and
         field norm, Bias = LearnedBias, provenance origin "learned" (History shows it; Rollback brings the
         previous one back). Every named sensor is checked first; each is stored through the store's transaction.
         Errors: UnknownSensor, NotRunning (nothing learned: the sensor is not drifting, learn = "off", or it
         was stored already), NotAllowed (what was learned is not good enough: the recent samples do not fit one
         sphere), StorageFailed, AccessDenied.
         A calibration learned from the GNSS course (SetCourseReference) that waits is accepted the same way when
         every named sensor (none named: any) has one and no bias learned in use: stored with origin "gnss". -->
    <method name="AcceptLearned">
      <arg type="as" name="sensors" direction="in"/>
    </method>

    <!-- Apply and store a calibration made elsewhere (magcalctl import FILE). It is judged like a sweep result:
         sensor: a configured sensor name. bias: 3 values, µT, sensor frame. correction: 9 values, row-major A⁻¹
         (h = correction·(raw − bias)), symmetric positive definite. field_norm: Hm in µT the correction is scaled
         to; 0 = use magcald's FieldNorm. sigma: σ̂ in µT (0 when unknown: HeadingAccuracy is then NaN while the sensor is used, and magcald-bridge
         sends no heading; with no sweep behind it, σ̂ alone sets HeadingAccuracy, about σ̂/H rad per sensor). source: what the client calls it (a file
         name, at most 1024 bytes; stored in the provenance with control and bidi characters escaped, may be empty).
         force: also apply a "poor" calibration; it never overrides a range: field_norm outside 1..200 µT (0 = use
         magcald's), a bias component beyond 10⁴ µT or sigma larger than field_norm are InvalidArgument.
         Its numbers are judged by the fit's own rules with the same limits (README, verdict reasons): rejected,
         never applied (NotAllowed): an eigenvalue of A outside [0.5, 2] (implausible_scale, wrong units?), bias
         plus field beyond the chip's range at its gain (implausible_bias), or sigma > 25 % of Hm (noise_too_high).
         Poor, applied only with force (NotAllowed otherwise): field_norm more than 7 % from FieldNorm
         (field_norm_mismatch), sigma > 5 % of Hm (noise_too_high), or ‖bias‖ > 10·Hm for a chip whose range is
         not known (implausible_bias).
         Stored atomically with provenance origin "import"; the previous calibration goes to the history (Rollback);
         the sensor keeps its stored alignment.
         Errors: UnknownSensor, InvalidArgument (NaN/inf, wrong lengths, a correction that is not symmetric positive
         definite, negative sigma or field_norm), AlreadyRunning (a collecting sweep includes the sensor),
         NotAllowed, StorageFailed, AccessDenied. -->
    <method name="ImportCalibration">
      <arg type="s" name="sensor" direction="in"/>
      <arg type="ad" name="bias" direction="in"/>
      <arg type="ad" name="correction" direction="in"/>
      <arg type="d" name="field_norm" direction="in"/>
      <arg type="d" name="sigma" direction="in"/>
      <arg type="s" name="source" direction="in"/>
      <arg type="b" name="force" direction="in"/>
    </method>

    <!-- Optional tilt input: the gravity vector measured by an accelerometer, platform frame (x forward, y right,
         z down; any unit, only the direction is used; a level platform at rest gives (0, 0, +g)).
         Headings are tilt-compensated with it until the next call. (0, 0, 0) clears it (headings assume a
         level platform again). Errors: InvalidArgument (NaN/inf, or a norm outside 1e-3..1e6, which overflowed,
         underflowed or is no gravity reading in g, m/s², mg or counts), AccessDenied. -->
    <method name="SetAttitude">
      <arg type="d" name="gravity_platform_x" direction="in"/>
      <arg type="d" name="gravity_platform_y" direction="in"/>
      <arg type="d" name="gravity_platform_z" direction="in"/>
    </method>

    <!-- A heading reference from GNSS (magcald-bridge sends it from gpsd's TPV reports, 1-5 Hz): the course over
         ground (true, degrees clockwise from north), the speed over ground (m/s) and the course's 1-σ error
         (degrees). The latest one is kept with the monotonic time it arrived (CourseReference); on straight, fast
         legs magcald learns from the references what a heading calibration learns, and checks the one in force
         ([calibration] learn decides what is stored: docs/gnss.md); course equals heading only when the vehicle goes straight and fast without
         sideslip (docs/gnss.md: crab angle, leeway, reversing, turns and slow speed break it), which the sender
         and the learner must judge. track_deg is wrapped into [0, 360).
         Errors: InvalidArgument (a non-finite number, speed_mps < 0, sigma_deg not in (0, 180]), AccessDenied. -->
    <method name="SetCourseReference">
      <arg type="d" name="track_deg" direction="in"/>
      <arg type="d" name="speed_mps" direction="in"/>
      <arg type="d" name="sigma_deg" direction="in"/>
    </method>

    <!-- The present load: the current in amperes (not a throttle), ≥ 0; 0 until the first call. In use every
         sensor whose calibration has an interference term reads h = Correction·(raw − (Bias + Interference·current_a));
         a collecting mode "interference" sweep takes each value with the time it arrived. Send it whenever
         the current changes (a current sensor's reading, 1-50 Hz); it stays until the next call.
         Errors: InvalidArgument (NaN/inf: "the load must be a finite number of amperes", below 0: "the load
         must be 0 A or more", above 5000 A: "at most 5000 A are accepted", e.g. milliamperes given),
         AccessDenied. -->
    <method name="SetLoad">
      <arg type="d" name="current_a" direction="in"/>
    </method>

    <!-- Ask for the Samples signal. The daemon sends Samples only while at least one client holds a claim.
         A client's claims are released by ReleaseStream or automatically when it leaves the bus.
         Calling it twice from one connection counts once. Open to everyone. -->
    <method name="ClaimStream"/>

    <!-- Drop this connection's stream claim. Errors: NotRunning (this connection holds no claim). -->
    <method name="ReleaseStream"/>

    <!-- One batch per acquisition cycle, only while some client holds a stream claim.
         time_us: cycle timestamp, µs of CLOCK_MONOTONIC: the point of the sensors' deadline grid (t0 + k/rate)
         the reads were made in. A read delayed past its deadline carries the cycle it was read in, never an
         earlier one, so the timestamp is within one period of the measurement. A batch is sent once every
         bus has delivered its part of the cycle (typically well under a millisecond after the reads).
         samples: one entry per sensor read in this cycle:
           name      sensor name
           time_us   the sample's timestamp, µs of CLOCK_MONOTONIC (lockstep across the sensors of one cycle)
           field     calibrated field, µT, platform frame (NaN when the sample is unusable)
           raw       raw field, µT, sensor frame
           heading   this sensor's magnetic heading, degrees [0, 360) (NaN unknown)
           flags     bit 0: no usable field (overflow or invalid sample; field is NaN), bit 1: the sensor is
                     disturbed (see Sensor1.Disturbed), bit 2: uncalibrated (identity calibration applied),
                     bit 3: reserved (0)
         heading:          array magnetic heading, degrees (NaN unknown)
         true_heading:     heading + declination, degrees (NaN unknown)
         heading_accuracy: 1-σ uncertainty of heading, degrees (NaN unknown) -->
    <signal name="Samples">
      <arg type="t" name="time_us"/>
      <arg type="a(st(ddd)(ddd)du)" name="samples"/>
      <arg type="d" name="heading"/>
      <arg type="d" name="true_heading"/>
      <arg type="d" name="heading_accuracy"/>
    </signal>

    <!-- Software version of the daemon, e.g. "0.1.0". -->
    <property name="Version" type="s" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="const"/>
    </property>

    <!-- Object paths of every configured sensor, in config order (enabled or not). -->
    <property name="Sensors" type="ao" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Sweep state: "idle" (none since start), "collecting" (a sweep runs), "fitted" (results wait for
         AcceptCalibration, see each sensor's PendingResult), "accepted", "cancelled", "failed" (see
         CalibrationMessage). -->
    <property name="CalibrationState" type="s" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Progress of the running (or last) sweep, 0..1 (the slowest selected sensor's progress). 0 when idle. -->
    <property name="CalibrationProgress" type="d" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Mode of the running (or last) calibration: "sphere", "level" or "heading"; "" before the first. -->
    <property name="CalibrationMode" type="s" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Mode "heading": the headings (degrees) of the holds recorded so far, in order; empty otherwise. -->
    <property name="CalibrationHeadingDone" type="ad" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Names of the sensors in the running (or last) sweep; empty when none. -->
    <property name="CalibrationSensors" type="as" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Why the last sweep failed (a sentence a person can act on), or what a person must know about a
         fitted one: a change of a sensor's distortion during it (state_change), naming the sensor and the
         time, with what to do; empty otherwise. -->
    <property name="CalibrationMessage" type="s" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Configured location: latitude (degrees, north positive), longitude (degrees, east positive), altitude
         (metres above the WGS-84 ellipsoid); (NaN, NaN, NaN) when [field] norm_uT is used instead. -->
    <property name="Location" type="(ddd)" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Reference field magnitude Hm the fits are scaled to, µT (from the magnetic model at the configured
         location, or [field] norm_uT). -->
    <property name="FieldNorm" type="d" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Where FieldNorm comes from: "config" ([field] norm_uT, which wins over a location), "model" (the
         magnetic model at [location]) or "estimated" (neither, or the model could not be loaded: FieldNorm
         is NaN and each fit estimates Hm). -->
    <property name="FieldNormSource" type="s" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Magnetic declination at the configured location, degrees, east positive; NaN when no location is
         configured (TrueHeading is then NaN too). -->
    <property name="Declination" type="d" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- A warning about the reference field, e.g. the date is outside the magnetic model's validity, or the
         location is too close to a magnetic pole for a heading; empty when there is none. -->
    <property name="FieldWarning" type="s" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Magnetic inclination (dip), degrees, down positive; NaN when no location is configured. -->
    <property name="Inclination" type="d" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Array magnetic heading of the platform, degrees [0, 360); NaN when unknown (no calibrated healthy sensor,
         or the field is too steep for a heading). Updated at most a few times per second here; every sample is in
         the Samples signal. -->
    <property name="Heading" type="d" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Heading + Declination, degrees [0, 360); NaN when either is unknown. -->
    <property name="TrueHeading" type="d" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- 1-σ uncertainty of Heading, degrees (docs/uncertainty.md §3: the calibration's covariance and the sample
         noise σ̂, averaged over the sensors used); NaN when Heading is unknown, and NaN when a sensor used has a
         calibration of unknown quality (imported with sigma 0, unknown): never 0. -->
    <property name="HeadingAccuracy" type="d" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Magnetic disturbance: "none", "external" (all sensors see it) or "local" (some sensors see it: see
         each sensor's Disturbed property). -->
    <property name="Disturbance" type="s" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Number of client connections holding a stream claim. -->
    <property name="StreamClients" type="u" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- Acquisition events lost since start because the main loop fell behind (bounded queue). -->
    <property name="DroppedEvents" type="t" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="true"/>
    </property>

    <!-- The latest SetLoad, A (0 before the first). Not announced by PropertiesChanged: read it with Get. -->
    <property name="Load" type="d" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="false"/>
    </property>

    <!-- The latest SetCourseReference: (track_deg in [0, 360), speed_mps, sigma_deg, time_us), time_us in µs of
         CLOCK_MONOTONIC when it arrived (the clock of Samples' time_us); (NaN, NaN, NaN, 0) before the first.
         Not announced by PropertiesChanged (it changes with every GNSS fix): read it with Get. -->
    <property name="CourseReference" type="(dddt)" access="read">
      <annotation name="org.freedesktop.DBus.Property.EmitsChangedSignal" value="false"/>
    </property>
  </interface>
</node>
