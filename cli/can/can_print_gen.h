/* can_print_gen.h - GENERATED from data/sparky.dbc by cli/can/gen_print.py; do not edit.
 *
 * Printing of decoded frames for `sparky-dyn can monitor`, through the
 * cantools-generated unpack/decode functions. frame_id is the id as the
 * DBC defines it (node 1; EstopBroadcast 0): map other nodes with
 * (id & 0x1F) | 0x20 first. */
#ifndef SPARKY_CLI_CAN_PRINT_GEN_H
#define SPARKY_CLI_CAN_PRINT_GEN_H

#include <stddef.h>
#include <stdint.h>

/** Message name for a DBC frame id, NULL if the DBC has none. */
const char *can_print_name(uint32_t frame_id);

/** Write " Name=value ..." for every signal into buf (always terminated,
 *  truncated to n), a value outside its DBC range marked "!".  Returns
 *  the number of such values (0: decoded cleanly), -1 for an id the DBC
 *  does not define, -2 for a length other than the message's. */
int can_print_signals(uint32_t frame_id, const uint8_t *data, uint8_t dlc, char *buf, size_t n);

#endif
