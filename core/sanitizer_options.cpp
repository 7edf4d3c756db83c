// Built only with DDSRL_SANITIZE (see core/CMakeLists.txt): AddressSanitizer's defaults for
// every ddsrl binary, the processes the fleet tests start included.
//
// new_delete_type_mismatch is off because Fast DDS 2.9.1 itself trips it: with statistics
// compiled in, deleting a DataReader frees a StatisticsReaderImpl (64 bytes) through its base
// RTPSReader (56 bytes), inside libfastrtps, at every reader deletion. Everything else stays on.
extern "C" const char* __asan_default_options() { return "new_delete_type_mismatch=0"; }
