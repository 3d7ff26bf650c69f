#pragma once
// /org/magcald/Magcald1: org.magcald.Manager1 (dbus/org.magcald.Manager1.xml) and
// org.freedesktop.DBus.ObjectManager for the sensor objects below it.
#include <string>
#include <vector>

#include <sdbus-c++/sdbus-c++.h>

#include "context.hpp"
#include "emitting-properties.h"
#include "fingerprint.hpp"
#include "manager1-adaptor.h"
#include "wire_names.hpp"

namespace magcald::dbus {

class ManagerObject final
    : public sdbus::AdaptorInterfaces<org::magcald::Manager1_adaptor, sdbus::ObjectManager_adaptor> {
public:
    ManagerObject(sdbus::IConnection& connection, Context& context);
    ~ManagerObject();
    ManagerObject(const ManagerObject&) = delete;
    ManagerObject& operator=(const ManagerObject&) = delete;

    // One Samples signal per batch. Loop thread only (toolchain.md §2.6).
    void emit_batch(const SampleBatch& batch);
    // PropertiesChanged for what changed since the last call. Loop thread.
    void emit_changes();
    // The fingerprint of every emitting property (xml::kManagerEmitting).
    static ChangeTracker::Snapshot properties(const ManagerView& view, const Config& config, const std::string& disturbance,
                                              unsigned stream_clients);

private:
    ChangeTracker::Snapshot snapshot();

    // org.magcald.Manager1
    void StartCalibration(const std::vector<std::string>& sensors) override;
    void CancelCalibration() override;
    void AcceptCalibration(const std::vector<std::string>& sensors) override;
    void ForceAcceptCalibration(const std::vector<std::string>& sensors) override;
    void AcceptLearned(const std::vector<std::string>& sensors) override;
    void ImportCalibration(const std::string& sensor, const std::vector<double>& bias, const std::vector<double>& correction,
                           const double& field_norm, const double& sigma, const std::string& source, const bool& force) override;
    void SetAttitude(const double& x, const double& y, const double& z) override;
    void SetCourseReference(const double& track_deg, const double& speed_mps, const double& sigma_deg) override;
    void SetLoad(const double& current_a) override;
    void StartCalibrationWithOptions(const std::vector<std::string>& sensors,
                                     const std::map<std::string, sdbus::Variant>& options) override;
    void NextHeading(const double& heading_deg) override;
    std::string CalibrationMode() override;
    std::vector<double> CalibrationHeadingDone() override;
    void ClaimStream() override;
    void ReleaseStream() override;
    std::string Version() override;
    std::vector<sdbus::ObjectPath> Sensors() override;
    std::string CalibrationState() override;
    double CalibrationProgress() override;
    std::vector<std::string> CalibrationSensors() override;
    std::string CalibrationMessage() override;
    sdbus::Struct<double, double, double> Location() override;
    double FieldNorm() override;
    std::string FieldNormSource() override;
    double Declination() override;
    std::string FieldWarning() override;
    double Inclination() override;
    double Heading() override;
    double TrueHeading() override;
    double HeadingAccuracy() override;
    std::string Disturbance() override;
    uint32_t StreamClients() override;
    uint64_t DroppedEvents() override;
    sdbus::Struct<double, double, double, uint64_t> CourseReference() override;
    double Load() override;

    Context& ctx_;
    ChangeTracker tracker_{xml::kManagerEmitting};
};

// Checks a list of sensor names from a caller: no empty names, no duplicates (InvalidArgument).
// A sensor name from a call: not empty, at most limits::kSensorNameBytes (InvalidArgument).
void check_sensor_name(const std::string& name, const char* method);
void check_sensor_list(const std::vector<std::string>& names, const char* method);

}  // namespace magcald::dbus
