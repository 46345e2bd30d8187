/* can_proto.c - the firmware's generated packing code and parameter table,
 * compiled into sparky-dyn from their one source in firmware/ (never copied):
 * the host tools and the firmware speak exactly the same DBC. */
#include "../../firmware/proto/sparky_can.c" /* NOLINT(bugprone-suspicious-include) */
#include "../../firmware/core/fw_params.c" /* NOLINT(bugprone-suspicious-include) */
