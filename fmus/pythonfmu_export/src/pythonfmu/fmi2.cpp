
#include "Logger.hpp"
#include "SlaveInstance.hpp"
#include "fmi/fmi2Functions.h"
#include "fmu_except.hpp"

#include <exception>
#include <limits>
#include <memory>
#include <optional>
#include <mutex>
#include <regex>
#include <string>
#include <unordered_set>

namespace
{

class Fmi2Logger : public pythonfmu::PyLogger
{

public:
    // gearcosim: the callbacks are copied (the host's struct need not outlive fmi2Instantiate).
    explicit Fmi2Logger(const std::string& instanceName, const fmi2CallbackFunctions* f)
        : PyLogger(instanceName)
        , f_(*f)
    { }

    // gearcosim: an error of the wrapper itself (a refused argument), or of a failed call (a Python
    // exception: a slave's refusal, FmiRefusal), logged whether or not debug logging is on, as FMUs log
    // their errors, with the category logStatusError (pythonfmu logged an exception only with logging on
    // and without a category, which a host's category filter dropped).
    void error(const std::string& message)
    {
        debugLog(fmi2Error, "logStatusError", message);
    }

protected:
    void debugLog(fmi2Status s, const std::string& category, const std::string& message) override
    {
        // gearcosim: no logger, no message (FMI 2.0 asks for one, but a host without is not refused).
        if (f_.logger == nullptr) return;
        // gearcosim: the message is a printf format for the logger (FMI 2.0): pass the text as the
        // argument of "%s", so that a '%' in it (a user's string in a refusal) is printed as is.
        f_.logger(f_.componentEnvironment, instanceName_.c_str(),
            s, category.empty() ? nullptr : category.c_str(), "%s", message.c_str());
    }

private:
    const fmi2CallbackFunctions f_;
};

// A struct that holds all the data for one model instance.
struct Fmi2Component
{

    Fmi2Component(std::unique_ptr<pythonfmu::SlaveInstance> slave, std::unique_ptr<Fmi2Logger> logger)
        : lastSuccessfulTime{std::numeric_limits<double>::quiet_NaN()}
        , slave(std::move(slave))
        , logger(std::move(logger))
    { }

    double lastSuccessfulTime{0};
    bool wantsToTerminate{false};

    std::unique_ptr<pythonfmu::SlaveInstance> slave;
    std::unique_ptr<Fmi2Logger> logger;
};

// gearcosim: argument checks. FMI 2.0 requires the pointers these functions take (the component, the
// arrays when nvr > 0, the FMU state and the places results are written to); pythonfmu 0.7 used them
// unchecked (a NULL one was a segmentation fault). A NULL or foreign one is refused with fmi2Error and
// a message through the host's logger that names the function and the argument.
fmi2Status refuse(Fmi2Component* component, const char* function, const std::string& why)
{
    component->logger->error(std::string(function) + ": " + why + "; the call was refused (FMI 2.0)");
    return fmi2Error;
}

// The FMU states this library handed out (fmi2GetFMUstate, fmi2DeSerializeFMUstate) and has not freed:
// a state pointer is used only when it is one of them, so a NULL, freed or foreign pointer is refused
// instead of being read as a Python object. One registry per loaded library: a state of one instance may
// be set into another instance of the same FMU (the slave checks that it fits).
std::mutex statesMutex;
std::unordered_set<fmi2FMUstate> liveStates;

bool isLiveState(fmi2FMUstate state)
{
    const std::lock_guard<std::mutex> lock(statesMutex);
    return state != nullptr && liveStates.count(state) > 0;
}

void addLiveState(fmi2FMUstate state)
{
    const std::lock_guard<std::mutex> lock(statesMutex);
    liveStates.insert(state);
}

void dropLiveState(fmi2FMUstate state)
{
    const std::lock_guard<std::mutex> lock(statesMutex);
    liveStates.erase(state);
}

const char* const NOT_A_STATE =
    "not an FMU state of this FMU (NULL, freed already, or not returned by fmi2GetFMUstate or "
    "fmi2DeSerializeFMUstate)";

} // namespace

// gearcosim: every function that takes a component refuses NULL (there is no logger to tell).
#define GCS_COMPONENT()                                        \
    if (c == nullptr) return fmi2Error;                        \
    const auto component = static_cast<Fmi2Component*>(c)

// gearcosim: an array argument must not be NULL when nvr > 0.
#define GCS_ARRAY(function, name, array)                                                         \
    if (nvr > 0 && (array) == nullptr)                                                           \
        return refuse(component, function, std::string(name) + " is NULL with nvr = " + std::to_string(nvr))


// FMI functions
extern "C" {

// =============================================================================
// FMI 2.0 functions
// =============================================================================


const char* fmi2GetTypesPlatform()
{
    return fmi2TypesPlatform;
}


const char* fmi2GetVersion()
{
    return "2.0";
}


fmi2Component fmi2Instantiate(fmi2String instanceName,
    fmi2Type fmuType,
    fmi2String fmuGUID,
    fmi2String fmuResourceLocation,
    const fmi2CallbackFunctions* functions,
    fmi2Boolean visible,
    fmi2Boolean loggingOn)
{
    // gearcosim: the arguments FMI 2.0 requires (the callbacks, the instance name, the GUID and the
    // resource location) are checked first; NULL is refused with a message when there is a logger.
    if (functions == nullptr) return nullptr;
    const char* missing = nullptr;
    if (instanceName == nullptr) {
        missing = "instanceName is NULL: give the instance a name";
    } else if (functions->allocateMemory == nullptr || functions->freeMemory == nullptr) {
        missing = "the callbacks allocateMemory and freeMemory are required";
    } else if (fmuGUID == nullptr) {
        missing = "fmuGUID is NULL: pass the guid of modelDescription.xml";
    } else if (fmuResourceLocation == nullptr) {
        missing = "fmuResourceLocation is NULL: pass the file URI of the FMU's resources folder";
    }
    if (missing != nullptr) {
        if (functions->logger != nullptr) {
            const std::string message = std::string("fmi2Instantiate: ") + missing + "; no instance created";
            functions->logger(functions->componentEnvironment, instanceName ? instanceName : "",
                fmi2Error, "logStatusError", "%s", message.c_str());  // gearcosim: the text as "%s"
        }
        return nullptr;
    }

    // Convert URI %20 to space
    auto resources = std::regex_replace(std::string(fmuResourceLocation), std::regex("%20"), " ");
    const auto find = resources.find("file://");

    if (find != std::string::npos) {
#ifdef _MSC_VER
        resources.replace(find, 8, "");
#else
        resources.replace(find, 7, "");
#endif
    }

    auto logger = std::make_unique<Fmi2Logger>(instanceName, functions);
    logger->setDebugLogging(loggingOn);

    try {

        auto instance = pythonfmu::createInstance(
            {logger.get(),
                visible == fmi2True,
                instanceName,
                resources,
                nullptr});

        auto component = std::make_unique<Fmi2Component>(std::move(instance), std::move(logger));
        return component.release();
    } catch (const std::exception& e) {
        logger->log(fmi2Fatal, e.what());
        return nullptr;
    }
}


void fmi2FreeInstance(fmi2Component c)
{
    if (c) {
        const auto component = static_cast<Fmi2Component*>(c);
        delete component;
    }
}


fmi2Status fmi2SetDebugLogging(
    fmi2Component c,
    fmi2Boolean loggingOn,
    size_t nCategories,
    const fmi2String categories[])
{
    GCS_COMPONENT();
    if (nCategories > 0 && categories == nullptr)
        return refuse(component, "fmi2SetDebugLogging", "categories is NULL with nCategories = " + std::to_string(nCategories));
    for (size_t i = 0; i < nCategories; ++i) {
        if (categories[i] == nullptr)
            return refuse(component, "fmi2SetDebugLogging", "categories[" + std::to_string(i) + "] is NULL");
    }

    std::vector<std::string> categoriesVec;
    if (nCategories > 0) {
        // Convert categories to std::vector<std::string>
        categoriesVec.reserve(nCategories);
        for (size_t i = 0; i < nCategories; ++i) {
            categoriesVec.emplace_back(categories[i]);
        }
    }

    component->logger->setDebugLogging(loggingOn, categoriesVec);

    return fmi2OK;
}


fmi2Status fmi2SetupExperiment(
    fmi2Component c,
    fmi2Boolean toleranceDefined,
    fmi2Real tolerance,
    fmi2Real startTime,
    fmi2Boolean stopTimeDefined,
    fmi2Real stopTime)
{
    GCS_COMPONENT();
    try {
        component->slave->SetupExperiment(
            startTime,
            stopTimeDefined ? std::optional(stopTime) : std::nullopt,
            toleranceDefined ? std::optional(tolerance) : std::nullopt);
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}


fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    GCS_COMPONENT();
    try {
        component->slave->EnterInitializationMode();
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}


fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    GCS_COMPONENT();
    try {
        component->slave->ExitInitializationMode();
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}


fmi2Status fmi2Terminate(fmi2Component c)
{
    GCS_COMPONENT();
    try {
        component->slave->Terminate();
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}


fmi2Status fmi2Reset(fmi2Component c)
{
    GCS_COMPONENT();
    try {
        component->slave->Reset();
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}


fmi2Status fmi2GetReal(
    fmi2Component c,
    const fmi2ValueReference vr[],
    size_t nvr,
    fmi2Real value[])
{
    GCS_COMPONENT();
    GCS_ARRAY("fmi2GetReal", "vr", vr);
    GCS_ARRAY("fmi2GetReal", "value", value);
    try {
        component->slave->GetReal(vr, nvr, value);
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}

fmi2Status fmi2GetInteger(
    fmi2Component c,
    const fmi2ValueReference vr[],
    size_t nvr,
    fmi2Integer value[])
{
    GCS_COMPONENT();
    GCS_ARRAY("fmi2GetInteger", "vr", vr);
    GCS_ARRAY("fmi2GetInteger", "value", value);
    try {
        component->slave->GetInteger(vr, nvr, value);
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}

fmi2Status fmi2GetBoolean(
    fmi2Component c,
    const fmi2ValueReference vr[],
    size_t nvr,
    fmi2Boolean value[])
{
    GCS_COMPONENT();
    GCS_ARRAY("fmi2GetBoolean", "vr", vr);
    GCS_ARRAY("fmi2GetBoolean", "value", value);
    try {
        component->slave->GetBoolean(vr, nvr, value);
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}

fmi2Status fmi2GetString(
    fmi2Component c,
    const fmi2ValueReference vr[],
    size_t nvr,
    fmi2String value[])
{
    GCS_COMPONENT();
    GCS_ARRAY("fmi2GetString", "vr", vr);
    GCS_ARRAY("fmi2GetString", "value", value);
    try {
        component->slave->GetString(vr, nvr, value);
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}


fmi2Status fmi2SetReal(
    fmi2Component c,
    const fmi2ValueReference vr[],
    size_t nvr,
    const fmi2Real value[])
{
    GCS_COMPONENT();
    GCS_ARRAY("fmi2SetReal", "vr", vr);
    GCS_ARRAY("fmi2SetReal", "value", value);
    try {
        component->slave->SetReal(vr, nvr, value);
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}

fmi2Status fmi2SetInteger(
    fmi2Component c,
    const fmi2ValueReference vr[],
    size_t nvr,
    const fmi2Integer value[])
{
    GCS_COMPONENT();
    GCS_ARRAY("fmi2SetInteger", "vr", vr);
    GCS_ARRAY("fmi2SetInteger", "value", value);
    try {
        component->slave->SetInteger(vr, nvr, value);
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}

fmi2Status fmi2SetBoolean(
    fmi2Component c,
    const fmi2ValueReference vr[],
    size_t nvr,
    const fmi2Boolean value[])
{
    GCS_COMPONENT();
    GCS_ARRAY("fmi2SetBoolean", "vr", vr);
    GCS_ARRAY("fmi2SetBoolean", "value", value);
    try {
        component->slave->SetBoolean(vr, nvr, value);
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}

fmi2Status fmi2SetString(
    fmi2Component c,
    const fmi2ValueReference vr[],
    size_t nvr,
    const fmi2String value[])
{
    GCS_COMPONENT();
    GCS_ARRAY("fmi2SetString", "vr", vr);
    GCS_ARRAY("fmi2SetString", "value", value);
    for (size_t i = 0; i < nvr && value != nullptr; ++i) {
        if (value[i] == nullptr)
            return refuse(component, "fmi2SetString", "value[" + std::to_string(i) + "] is NULL (a String is never NULL; \"\" is the empty one)");
    }
    try {
        component->slave->SetString(vr, nvr, value);
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}


fmi2Status fmi2GetFMUstate(
    fmi2Component c,
    fmi2FMUstate* state)
{
    GCS_COMPONENT();
    if (state == nullptr)
        return refuse(component, "fmi2GetFMUstate", "FMUstate (where the state is returned) is NULL");
    try {
        // gearcosim: a state passed in (FMI 2.0: one from an earlier call, to be updated) is replaced by
        // the new one and freed; anything else in *state is overwritten, as pythonfmu did.
        fmi2FMUstate previous = *state;
        fmi2FMUstate fresh = nullptr;
        component->slave->GetFMUstate(fresh);
        addLiveState(fresh);
        if (previous != nullptr && previous != fresh && isLiveState(previous)) {
            dropLiveState(previous);
            component->slave->FreeFMUstate(previous);
        }
        *state = fresh;
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}

fmi2Status fmi2SetFMUstate(
    fmi2Component c,
    fmi2FMUstate state)
{
    GCS_COMPONENT();
    if (!isLiveState(state)) return refuse(component, "fmi2SetFMUstate", NOT_A_STATE);
    try {
        component->slave->SetFMUstate(state);
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}

fmi2Status fmi2FreeFMUstate(
    fmi2Component c,
    fmi2FMUstate* state)
{
    GCS_COMPONENT();
    if (state == nullptr)
        return refuse(component, "fmi2FreeFMUstate", "FMUstate (the address of the state to free) is NULL");
    if (*state == nullptr) return fmi2OK; // FMI 2.0: a NULL state is ignored
    if (!isLiveState(*state)) return refuse(component, "fmi2FreeFMUstate", NOT_A_STATE);
    try {
        dropLiveState(*state);
        component->slave->FreeFMUstate(*state);
        *state = nullptr; // FMI 2.0: the function returns a null pointer in FMUstate
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}

fmi2Status fmi2SerializedFMUstateSize(
    fmi2Component c,
    fmi2FMUstate state,
    size_t* size)
{
    GCS_COMPONENT();
    if (!isLiveState(state)) return refuse(component, "fmi2SerializedFMUstateSize", NOT_A_STATE);
    if (size == nullptr)
        return refuse(component, "fmi2SerializedFMUstateSize", "size (where the size is returned) is NULL");
    try {
        *size = component->slave->SerializedFMUstateSize(state);
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}

fmi2Status fmi2SerializeFMUstate(
    fmi2Component c,
    fmi2FMUstate state,
    fmi2Byte bytes[],
    size_t size)
{
    GCS_COMPONENT();
    if (!isLiveState(state)) return refuse(component, "fmi2SerializeFMUstate", NOT_A_STATE);
    if (bytes == nullptr) return refuse(component, "fmi2SerializeFMUstate", "serializedState (the buffer) is NULL");
    try {
        // gearcosim: the slave writes only when the state fits into size bytes (else a std::runtime_error
        // that names both sizes: fmi2Error, nothing written).
        component->slave->SerializeFMUstate(state, bytes, size);
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}

fmi2Status fmi2DeSerializeFMUstate(
    fmi2Component c,
    const fmi2Byte bytes[],
    size_t size,
    fmi2FMUstate* state)
{
    GCS_COMPONENT();
    if (bytes == nullptr)
        return refuse(component, "fmi2DeSerializeFMUstate", "serializedState (the bytes) is NULL");
    if (state == nullptr)
        return refuse(component, "fmi2DeSerializeFMUstate", "FMUstate (where the state is returned) is NULL");
    try {
        fmi2FMUstate previous = *state;
        fmi2FMUstate fresh = nullptr;
        component->slave->DeSerializeFMUstate(bytes, size, fresh);
        addLiveState(fresh);
        if (previous != nullptr && previous != fresh && isLiveState(previous)) {
            dropLiveState(previous);
            component->slave->FreeFMUstate(previous);
        }
        *state = fresh;
        return fmi2OK;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}


fmi2Status fmi2GetDirectionalDerivative(
    fmi2Component c,
    const fmi2ValueReference[],
    size_t,
    const fmi2ValueReference[],
    size_t,
    const fmi2Real[],
    fmi2Real[])
{
    GCS_COMPONENT();
    component->logger->log(
        fmi2Error,
        "cppfmu",
        "FMI function not supported: fmi2GetDirectionalDerivative");
    return fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(
    fmi2Component c,
    const fmi2ValueReference[],
    size_t,
    const fmi2Integer[],
    const fmi2Real[])
{
    GCS_COMPONENT();
    component->logger->log(
        fmi2Error,
        "cppfmu",
        "FMI function not supported: fmi2SetRealInputDerivatives");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(
    fmi2Component c,
    const fmi2ValueReference[],
    size_t,
    const fmi2Integer[],
    fmi2Real[])
{
    GCS_COMPONENT();
    component->logger->log(
        fmi2Error,
        "cppfmu",
        "FMI function not supported: fmiGetRealOutputDerivatives");
    return fmi2Error;
}

fmi2Status fmi2DoStep(
    fmi2Component c,
    fmi2Real currentCommunicationPoint,
    fmi2Real communicationStepSize,
    fmi2Boolean /*noSetFMUStatePriorToCurrentPoint*/)
{
    GCS_COMPONENT();
    try {
        double endTime = currentCommunicationPoint;
        const auto ok = component->slave->DoStep(
            currentCommunicationPoint,
            communicationStepSize);
        if (ok) {
            component->lastSuccessfulTime =
                currentCommunicationPoint + communicationStepSize;
            return fmi2OK;
        }

        component->lastSuccessfulTime = endTime;
        component->wantsToTerminate = true;
        return fmi2Discard;
    } catch (const pythonfmu::fatal_error& e) {
        component->logger->log(fmi2Fatal, e.what());
        return fmi2Fatal;
    } catch (const std::exception& e) {
        component->logger->error(e.what()); // gearcosim: logged whatever the logging setting
        return fmi2Error;
    }
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    GCS_COMPONENT();
    component->logger->log(
        fmi2Error,
        "FMI function not supported: fmi2CancelStep");
    return fmi2Error;
}


/* Inquire slave status */
fmi2Status fmi2GetStatus(
    fmi2Component c,
    const fmi2StatusKind,
    fmi2Status* value)
{
    GCS_COMPONENT();
    if (value == nullptr) return refuse(component, "fmi2GetStatus", "value is NULL");
    component->logger->log(
        fmi2Error,
        "FMI function not supported: fmi2GetStatus");
    return fmi2Error;
}

fmi2Status fmi2GetRealStatus(
    fmi2Component c,
    const fmi2StatusKind s,
    fmi2Real* value)
{
    GCS_COMPONENT();
    if (value == nullptr) return refuse(component, "fmi2GetRealStatus", "value is NULL");
    if (s == fmi2LastSuccessfulTime) {
        *value = component->lastSuccessfulTime;
        return fmi2OK;
    } else {
        component->logger->log(
            fmi2Discard,
            "Invalid status inquiry for fmi2GetRealStatus");
        return fmi2Discard;
    }
}

fmi2Status fmi2GetIntegerStatus(
    fmi2Component c,
    const fmi2StatusKind,
    fmi2Integer*)
{
    GCS_COMPONENT();
    component->logger->log(
        fmi2Discard,
        "FMI function not supported: fmi2GetIntegerStatus");
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(
    fmi2Component c,
    const fmi2StatusKind s,
    fmi2Boolean* value)
{
    GCS_COMPONENT();
    if (value == nullptr) return refuse(component, "fmi2GetBooleanStatus", "value is NULL");
    if (s == fmi2Terminated) {
        *value = component->wantsToTerminate ? fmi2True : fmi2False;
        return fmi2OK;
    }
    component->logger->log(
        fmi2Discard, "FMI function not supported: fmi2GetBooleanStatus");
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(
    fmi2Component c,
    const fmi2StatusKind,
    fmi2String*)
{
    GCS_COMPONENT();
    component->logger->log(
        fmi2Discard, "FMI function not supported: fmi2GetStringStatus");
    return fmi2Discard;
}
}
