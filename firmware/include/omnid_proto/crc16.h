/* CRC-16/CCITT-FALSE, the frame check of the omnid protocol (docs/protocol.md, "Frames").
 *
 * Polynomial 0x1021, initial value 0xFFFF, not reflected, no final xor.
 * Check value: omnid_crc16("123456789", 9) == 0x29B1.
 *
 * Two software implementations are always compiled and tested:
 *   omnid_crc16_update_table   256-entry table (512 bytes of flash), ~1 table look-up per byte;
 *   omnid_crc16_update_bitwise no table, 8 shift/xor steps per byte.
 * omnid_crc16_update / omnid_crc16_byte (used by the decoder and the frame writer) select one:
 *   default                    the table;
 *   -DOMNID_CRC16_BITWISE      the bitwise loop (saves the table's flash);
 *   -DOMNID_CRC16_EXTERNAL     neither: the port provides omnid_crc16_update and omnid_crc16_byte
 *                              itself, e.g. on the TM4C123's CRC module (CCITT polynomial, seed
 *                              0xFFFF, no reflection, no final xor), with the same semantics.
 *                              The hook must be callable from the UART interrupt.
 */
#ifndef OMNID_PROTO_CRC16_H
#define OMNID_PROTO_CRC16_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define OMNID_CRC16_INIT ((uint16_t)0xFFFFu)

/* Continue a CRC over len more bytes; start with OMNID_CRC16_INIT. data may be NULL if len is 0. */
uint16_t omnid_crc16_update(uint16_t crc, const uint8_t *data, size_t len);
/* Continue a CRC over one byte (the decoder's per-byte step). */
uint16_t omnid_crc16_byte(uint16_t crc, uint8_t byte);

uint16_t omnid_crc16_update_table(uint16_t crc, const uint8_t *data, size_t len);
uint16_t omnid_crc16_update_bitwise(uint16_t crc, const uint8_t *data, size_t len);

/* The CRC of a whole buffer: omnid_crc16_update(OMNID_CRC16_INIT, data, len). */
uint16_t omnid_crc16(const uint8_t *data, size_t len);

#ifdef __cplusplus
}
#endif

#endif
