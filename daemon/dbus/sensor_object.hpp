#pragma once
// /org/magcald/Magcald1/sensors/<name>, interface org.magcald.Sensor1 (dbus/org.magcald.Sensor1.xml).
#include <string>

#include <sdbus-c++/sdbus-c++.h>

#include "context.hpp"
#include "emitting-properties.h"
#include "fingerprint.hpp"
#include "sensor1-adaptor.h"

namespace magcald::dbus {

class SensorObject final
    : public sdbus::AdaptorInterfaces<org::magcald::Sensor1_adaptor, sdbus::ManagedObject_adaptor> {
public:
    SensorObject(sdbus::IConnection& connection, std::string name, Context& context);
    ~SensorObject();
    SensorObject(const SensorObject&) = delete;
    SensorObject& operator=(const SensorObject&) = delete;

    const std::string& name() const { return name_; }
    // Emits PropertiesChanged for the properties whose value changed since the last call. Loop thread.
    void emit_changes();
    // The fingerprint of every emitting property (xml::kSensorEmitting) of one sensor's view.
    static ChangeTracker::Snapshot properties(const SensorView& view, const SweepReport* pending);

private:
    const SensorView& view();
    ChangeTracker::Snapshot snapshot();

    // org.magcald.Sensor1
    void ResetCalibration() override;
    std::string History() override;
    void Rollback(const uint32_t& n) override;
    std::vector<sdbus::Struct<double, double, double, double>> GetSweepSamples() override;
    std::string Name() override;
    std::string State() override;
    std::string FaultReason() override;
    std::string Device() override;
    sdbus::Struct<double, double, double> Field() override;
    sdbus::Struct<double, double, double> RawField() override;
    double Heading() override;
    bool Disturbed() override;
    std::string Health() override;
    std::vector<double> Disagreement() override;
    std::vector<double> Drift() override;
    std::vector<double> LearnedBias() override;
    double Temperature() override;
    std::vector<double> TemperatureCoefficients() override;

    std::vector<double> Interference() override;
    std::vector<double> Bias() override;
    std::vector<double> Correction() override;
    double Sigma() override;
    double Coverage() override;
    std::vector<std::string> MissingDirections() override;
    std::string Verdict() override;
    std::vector<std::string> Reasons() override;
    double CalibrationAge() override;
    double AlignmentAngle() override;
    std::vector<double> MountingSuspect() override;
    std::map<std::string, sdbus::Variant> PendingResult() override;
    double RateHz() override;
    uint64_t SampleCount() override;
    uint64_t MissedDeadlines() override;
    bool RealTime() override;
    std::map<std::string, uint64_t> ErrorCounts() override;
    std::string CalibrationMode() override;
    std::vector<std::string> Determined() override;
    std::vector<sdbus::Struct<double, double>> Deviation() override;
    std::vector<double> DeviationCoefficients() override;
    std::vector<sdbus::Struct<double, double>> DeviationBefore() override;
    std::vector<double> DeviationCoefficientsBefore() override;

    std::string name_;
    Context& ctx_;
    ChangeTracker tracker_{xml::kSensorEmitting};
    SensorView gone_;   // returned once the sensor left the configuration (until the object is removed)
};

}  // namespace magcald::dbus
