#!/usr/bin/env python3
# mcap_check.py: an independent structural checker of MCAP files (https://mcap.dev/spec, format
# version 0), written from the specification alone to cross-check the files that vsearch's recorder
# writes. Standard library only, except that chunks with compression "zstd" need the zstandard
# module (Debian: python3-zstandard, imported only when such a chunk is met). Prints one JSON line
# on success (exit 0); the first problem found, with its byte offset, on stderr otherwise (exit 1);
# exit 2 when the file cannot be checked here (zstandard missing).
import argparse
import json
import struct
import sys
import zlib

MAGIC = b"\x89MCAP0\r\n"

HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX, CHUNK_INDEX = range(0x01, 0x09)
ATTACHMENT, ATTACHMENT_INDEX, STATISTICS, METADATA, METADATA_INDEX, SUMMARY_OFFSET, DATA_END = range(0x09, 0x10)
NAMES = {
    HEADER: "Header", FOOTER: "Footer", SCHEMA: "Schema", CHANNEL: "Channel", MESSAGE: "Message",
    CHUNK: "Chunk", MESSAGE_INDEX: "Message Index", CHUNK_INDEX: "Chunk Index", ATTACHMENT: "Attachment",
    ATTACHMENT_INDEX: "Attachment Index", STATISTICS: "Statistics", METADATA: "Metadata",
    METADATA_INDEX: "Metadata Index", SUMMARY_OFFSET: "Summary Offset", DATA_END: "Data End",
}
DATA_OPS = {SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX, ATTACHMENT, METADATA}
SUMMARY_OPS = {SCHEMA, CHANNEL, CHUNK_INDEX, ATTACHMENT_INDEX, METADATA_INDEX, STATISTICS}
CHUNK_OPS = {SCHEMA, CHANNEL, MESSAGE}
MAX_UNCOMPRESSED = 1 << 30  # the largest uncompressed_size of a compressed chunk that is accepted
ZSTD_STEP = 4096            # compressed bytes fed to zstd at a time (bounds the output per step)


class Bad(Exception):
    def __init__(self, what, offset):
        super().__init__(what)
        self.what = what
        self.offset = offset


class CannotCheck(Exception):
    """The file may be fine, but this Python cannot check it (a module is missing)."""

    def __init__(self, what, offset):
        super().__init__(what)
        self.what = what
        self.offset = offset


_zstandard = None


def zstandard_module(offset):
    """The zstandard module, imported on first use (only zstd chunks need it)."""
    global _zstandard
    if _zstandard is None:
        try:
            import zstandard
        except ImportError:
            raise CannotCheck("a zstd chunk needs the Python module zstandard, which %s lacks: install "
                              "python3-zstandard (apt-get install python3-zstandard; tools/setup.sh does) and "
                              "run this with /usr/bin/python3" % sys.executable, offset)
        _zstandard = zstandard
    return _zstandard


def unzstd(raw, usize, off):
    """raw (the zstd data of the Chunk record at off: one or more frames) decompressed, which must
    give exactly usize bytes; output is bounded while decompressing."""
    if usize > MAX_UNCOMPRESSED:
        raise Bad("Chunk uncompressed_size %d is above the 1 GiB limit" % usize, off)
    zstandard = zstandard_module(off)
    out = bytearray()
    pos = 0
    try:
        while pos < len(raw):  # frame after frame
            declared = zstandard.frame_content_size(raw[pos:])
            if declared > usize - len(out):
                raise Bad("Chunk uncompressed_size %d but its zstd frame at %d holds %d bytes" % (usize, pos, declared),
                          off)
            obj = zstandard.ZstdDecompressor().decompressobj()
            while not obj.eof:
                if pos >= len(raw):
                    raise Bad("chunk zstd data does not decompress: truncated frame", off)
                piece = raw[pos:pos + ZSTD_STEP]
                pos += len(piece)
                out += obj.decompress(piece)
                if len(out) > usize:
                    raise Bad("Chunk uncompressed_size %d but its zstd data holds more" % usize, off)
            pos -= len(obj.unused_data)
    except zstandard.ZstdError as e:
        raise Bad("chunk zstd data does not decompress: %s" % e, off)
    if len(out) != usize:
        raise Bad("Chunk uncompressed_size %d but its zstd data holds %d bytes" % (usize, len(out)), off)
    return out


def name(op):
    return "%s (0x%02x)" % (NAMES[op], op) if op in NAMES else "opcode 0x%02x" % op


class Fields:
    """Little-endian fields of data[pos:end], offsets absolute in the file."""

    def __init__(self, data, pos, end, what):
        self.data, self.pos, self.end, self.what = data, pos, end, what

    def take(self, n):
        if self.end - self.pos < n:
            raise Bad("%s: a field of %d bytes runs past the end of the record (%d left)"
                      % (self.what, n, self.end - self.pos), self.pos)
        b = self.data[self.pos:self.pos + n]
        self.pos += n
        return b

    def u8(self):
        return self.take(1)[0]

    def u16(self):
        return struct.unpack("<H", self.take(2))[0]

    def u32(self):
        return struct.unpack("<I", self.take(4))[0]

    def u64(self):
        return struct.unpack("<Q", self.take(8))[0]

    def sized(self, prefix_u64=False):
        at = self.pos
        n = self.u64() if prefix_u64 else self.u32()
        if n > self.end - self.pos:
            raise Bad("%s: a length prefix of %d runs past the end of the record" % (self.what, n), at)
        start = self.pos
        self.pos += n
        return start, n

    def string(self):
        start, n = self.sized()
        try:
            return bytes(self.data[start:start + n]).decode("utf-8")
        except UnicodeDecodeError:
            raise Bad("%s: a string that is not UTF-8" % self.what, start - 4)

    def sub(self):
        start, n = self.sized()
        return Fields(self.data, start, start + n, self.what)

    def string_map(self):
        at = self.pos
        f = self.sub()
        out = {}
        while f.pos < f.end:
            k = f.string()
            v = f.string()
            if k in out:
                raise Bad("%s: duplicate map key %r" % (self.what, k), at)
            out[k] = v
        return out

    def id_count_map(self):
        at = self.pos
        f = self.sub()
        out = {}
        while f.pos < f.end:
            k = f.u16()
            v = f.u64()
            if k in out:
                raise Bad("%s: duplicate map key %d" % (self.what, k), at)
            out[k] = v
        return out

    def done(self):
        if self.pos != self.end:
            raise Bad("%s: %d bytes left over after the last field" % (self.what, self.end - self.pos), self.pos)


def record_at(data, pos, limit, where):
    """(opcode, offset, content start, end) of the record at pos, which must end by limit."""
    if limit - pos < 9:
        raise Bad("truncated record: %d bytes left before the end of %s, a record needs 9" % (limit - pos, where), pos)
    op = data[pos]
    (length,) = struct.unpack_from("<Q", data, pos + 1)
    if length > limit - pos - 9:
        raise Bad("truncated record: opcode 0x%02x length %d runs past the end of %s" % (op, length, where), pos)
    return op, pos, pos + 9, pos + 9 + length


class Checker:
    def __init__(self, data):
        self.data = data
        self.schemas = {}       # id -> (name, encoding, data)
        self.channels = {}      # id -> (schema_id, topic, encoding, metadata)
        self.schema_order = []
        self.counts = {}        # channel id -> messages
        self.times = []         # every message log_time
        self.chunks = {}        # offset -> dict
        self.attachments = {}   # offset -> tuple of its indexable fields
        self.metadata = {}      # offset -> (length, name)

    def fields(self, op, start, end):
        return Fields(self.data, start, end, name(op) + " record")

    def schema(self, off, start, end):
        f = self.fields(SCHEMA, start, end)
        sid = f.u16()
        value = (f.string(), f.string())
        ds, dn = f.sized()
        value = value + (bytes(self.data[ds:ds + dn]),)
        f.done()
        if sid == 0:
            raise Bad("Schema with id 0 (reserved)", off)
        if sid in self.schemas:
            if self.schemas[sid] != value:
                raise Bad("Schema %d repeated with different content" % sid, off)
        else:
            self.schemas[sid] = value
            self.schema_order.append(sid)

    def channel(self, off, start, end):
        f = self.fields(CHANNEL, start, end)
        cid = f.u16()
        value = (f.u16(), f.string(), f.string(), f.string_map())
        f.done()
        if value[0] != 0 and value[0] not in self.schemas:
            raise Bad("Channel %d refers to unknown schema %d" % (cid, value[0]), off)
        if cid in self.channels:
            if self.channels[cid] != value:
                raise Bad("Channel %d repeated with different content" % cid, off)
        else:
            self.channels[cid] = value

    def message(self, off, start, end):
        f = self.fields(MESSAGE, start, end)
        cid = f.u16()
        f.u32()
        log_time = f.u64()
        f.u64()
        if cid not in self.channels:
            raise Bad("Message on unknown channel %d" % cid, off)
        self.counts[cid] = self.counts.get(cid, 0) + 1
        self.times.append(log_time)
        return cid, log_time

    def chunk(self, off, start, end):
        f = self.fields(CHUNK, start, end)
        t0, t1, usize, crc = f.u64(), f.u64(), f.u64(), f.u32()
        compression = f.string()
        rs, rn = f.sized(prefix_u64=True)
        f.done()
        if compression == "":
            if usize != rn:
                raise Bad("Chunk uncompressed_size %d but %d bytes of records" % (usize, rn), off)
            if crc != 0 and zlib.crc32(self.data[rs:rs + rn]) != crc:
                raise Bad("Chunk uncompressed_crc mismatch", off)
            messages = self.chunk_records(rs, rn)
        elif compression == "zstd":
            records = unzstd(self.data[rs:rs + rn], usize, off)
            if crc != 0 and zlib.crc32(records) != crc:
                raise Bad("Chunk uncompressed_crc mismatch (of the decompressed records)", off)
            # The records are checked in their own buffer, whose offsets are not the file's: a
            # problem among them is reported at the Chunk record, naming its offset in the records.
            file = self.data
            self.data = memoryview(records)
            try:
                messages = self.chunk_records(0, len(records))
            except Bad as e:
                raise Bad("%s (at offset %d of the zstd chunk's decompressed records)" % (e.what, e.offset),
                          off) from None
            finally:
                self.data = file
        else:
            raise Bad("Chunk compression %r is not supported (only \"\" and \"zstd\")" % compression, off)
        times = [t for _, t in messages.values()]
        want = (min(times), max(times)) if times else (0, 0)
        if (t0, t1) != want:
            raise Bad("Chunk times %d..%d but its messages' are %d..%d" % ((t0, t1) + want), off)
        self.chunks[off] = {"length": end - off, "t0": t0, "t1": t1, "usize": usize, "csize": rn,
                            "compression": compression, "messages": messages, "indexes": {},
                            "index_length": 0, "indexed": False}

    def chunk_records(self, rs, rn):
        """Checks the records self.data[rs:rs + rn] of a chunk; {offset from rs: (channel, log_time)}
        of its messages."""
        messages = {}
        pos = rs
        while pos < rs + rn:
            op, ioff, istart, iend = record_at(self.data, pos, rs + rn, "the chunk's records")
            if op == SCHEMA:
                self.schema(ioff, istart, iend)
            elif op == CHANNEL:
                self.channel(ioff, istart, iend)
            elif op == MESSAGE:
                messages[ioff - rs] = self.message(ioff, istart, iend)
            elif op in NAMES:
                raise Bad("%s record inside a Chunk" % name(op), ioff)
            pos = iend
        return messages

    def message_index(self, chunk, off, start, end):
        f = self.fields(MESSAGE_INDEX, start, end)
        cid = f.u16()
        entries = f.sub()
        f.done()
        while entries.pos < entries.end:
            log_time, rel = entries.u64(), entries.u64()
            target = chunk["messages"].get(rel)
            if target is None:
                raise Bad("Message Index entry offset %d is not a Message record of the chunk" % rel, off)
            if target != (cid, log_time):
                raise Bad("Message Index entry (channel %d, log_time %d) points at channel %d, log_time %d"
                          % ((cid, log_time) + target), off)
        if cid in chunk["indexes"]:
            raise Bad("two Message Index records of channel %d after one chunk" % cid, off)
        chunk["indexes"][cid] = off
        chunk["index_length"] += end - off

    def attachment(self, off, start, end):
        f = self.fields(ATTACHMENT, start, end)
        log_time, create_time = f.u64(), f.u64()
        aname, media = f.string(), f.string()
        _, dn = f.sized(prefix_u64=True)
        crc_at = f.pos
        crc = f.u32()
        f.done()
        if crc != 0 and zlib.crc32(self.data[start:crc_at]) != crc:
            raise Bad("Attachment CRC mismatch", off)
        self.attachments[off] = (end - off, log_time, create_time, dn, aname, media)

    def run(self):
        data = self.data
        size = len(data)
        if data[:8] != MAGIC:
            raise Bad("bad or missing leading magic", 0)
        op, off, start, end = record_at(data, 8, size, "the file")
        if op != HEADER:
            raise Bad("the first record is %s, not a Header" % name(op), off)
        f = self.fields(HEADER, start, end)
        f.string()  # profile
        f.string()  # library
        f.done()
        pos = end

        # Data section, up to and including Data End.
        chunk = None  # the chunk whose Message Index records may follow
        metadata_count = 0
        while True:
            op, off, start, end = record_at(data, pos, size, "the file")
            if op != MESSAGE_INDEX:
                chunk = None
            if op == DATA_END:
                f = self.fields(op, start, end)
                crc = f.u32()
                f.done()
                if crc != 0 and zlib.crc32(data[:off]) != crc:
                    raise Bad("Data End data_section_crc mismatch", off)
                pos = end
                break
            if op == SCHEMA:
                self.schema(off, start, end)
            elif op == CHANNEL:
                self.channel(off, start, end)
            elif op == MESSAGE:
                self.message(off, start, end)
            elif op == CHUNK:
                self.chunk(off, start, end)
                chunk = self.chunks[off]
            elif op == MESSAGE_INDEX:
                if chunk is None:
                    raise Bad("Message Index record not after a Chunk", off)
                self.message_index(chunk, off, start, end)
            elif op == ATTACHMENT:
                self.attachment(off, start, end)
            elif op == METADATA:
                f = self.fields(op, start, end)
                mname = f.string()
                f.string_map()
                f.done()
                self.metadata[off] = (end - off, mname)
                metadata_count += 1
            elif op in NAMES:
                raise Bad("%s record in the data section (before Data End)" % name(op), off)
            pos = end

        # Summary and summary offset sections, Footer, magic.
        after_data_end = pos
        summary = []  # (op, off, start, end)
        while True:
            op, off, start, end = record_at(data, pos, size, "the file")
            if op == FOOTER:
                break
            summary.append((op, off, start, end))
            pos = end
        footer = off
        f = self.fields(FOOTER, start, end)
        summary_start, summary_offset_start, summary_crc = f.u64(), f.u64(), f.u32()
        f.done()
        if data[end:] != MAGIC:
            raise Bad("the Footer is not followed by exactly the magic", end)
        offset_recs = [r for r in summary if r[0] == SUMMARY_OFFSET]
        plain = [r for r in summary if r[0] != SUMMARY_OFFSET]
        if offset_recs:
            first = summary.index(offset_recs[0])
            for r in summary[first:]:
                if r[0] in NAMES and r[0] != SUMMARY_OFFSET:
                    raise Bad("%s record among the Summary Offset records" % name(r[0]), r[1])
        want_start = plain[0][1] if plain else 0
        want_offsets = offset_recs[0][1] if offset_recs else 0
        if summary_start != want_start:
            raise Bad("Footer summary_start %d, expected %d" % (summary_start, want_start), footer + 9)
        if summary_offset_start != want_offsets:
            raise Bad("Footer summary_offset_start %d, expected %d" % (summary_offset_start, want_offsets),
                      footer + 17)
        if summary_crc != 0 and zlib.crc32(data[after_data_end:footer + 25]) != summary_crc:
            raise Bad("Footer summary_crc mismatch", footer)

        by_offset = {r[1]: i for i, r in enumerate(summary)}
        stats = None
        for op, off, start, end in summary:
            f = self.fields(op, start, end)
            if op == SCHEMA:
                self.schema(off, start, end)
            elif op == CHANNEL:
                self.channel(off, start, end)
            elif op == STATISTICS:
                if stats is not None:
                    raise Bad("a second Statistics record", off)
                stats = (off, f.u64(), f.u16(), f.u32(), f.u32(), f.u32(), f.u32(), f.u64(), f.u64(),
                         f.id_count_map())
                f.done()
            elif op == CHUNK_INDEX:
                t0, t1, coff, clen = f.u64(), f.u64(), f.u64(), f.u64()
                mio = f.id_count_map()
                milen = f.u64()
                comp = f.string()
                csize, usize = f.u64(), f.u64()
                f.done()
                c = self.chunks.get(coff)
                if c is None:
                    raise Bad("Chunk Index chunk_start_offset %d is not a Chunk record" % coff, off)
                if c["indexed"]:
                    raise Bad("a second Chunk Index for the chunk at %d" % coff, off)
                c["indexed"] = True
                got = (clen, t0, t1, comp, csize, usize, milen)
                want = (c["length"], c["t0"], c["t1"], c["compression"], c["csize"], c["usize"], c["index_length"])
                if got != want:
                    raise Bad("Chunk Index (length, times, compression, sizes, index length) %r but the chunk "
                              "has %r" % (got, want), off)
                for cid, mi_off in mio.items():
                    if c["indexes"].get(cid) != mi_off:
                        raise Bad("Chunk Index message_index_offsets[%d] = %d is not that chunk's Message Index "
                                  "of that channel" % (cid, mi_off), off)
            elif op == ATTACHMENT_INDEX:
                aoff = f.u64()
                got = (f.u64(), f.u64(), f.u64(), f.u64(), f.string(), f.string())
                f.done()
                if self.attachments.get(aoff) != got:
                    raise Bad("Attachment Index does not match an Attachment record at %d" % aoff, off)
            elif op == METADATA_INDEX:
                moff, mlen, mname = f.u64(), f.u64(), f.string()
                f.done()
                if self.metadata.get(moff) != (mlen, mname):
                    raise Bad("Metadata Index does not match a Metadata record at %d" % moff, off)
            elif op == SUMMARY_OFFSET:
                gop, gstart, glen = f.u8(), f.u64(), f.u64()
                f.done()
                i = by_offset.get(gstart)
                if i is None or summary[i][0] == SUMMARY_OFFSET or glen == 0:
                    raise Bad("Summary Offset group_start %d (length %d) is not a summary group" % (gstart, glen),
                              off)
                total = 0
                while total < glen:
                    if i >= len(summary) or summary[i][0] != gop:
                        raise Bad("Summary Offset group of %s at %d holds other records" % (name(gop), gstart),
                                  off)
                    total += summary[i][3] - summary[i][1]
                    i += 1
                if total != glen:
                    raise Bad("Summary Offset group_length %d does not end on a record boundary" % glen, off)
            elif op in NAMES:
                raise Bad("%s record in the summary section" % name(op), off)

        messages = sum(self.counts.values())
        if stats is not None:
            soff = stats[0]
            times = (min(self.times), max(self.times)) if self.times else (0, 0)
            checks = [
                ("message_count", stats[1], messages),
                ("schema_count", stats[2], len(self.schemas)),
                ("channel_count", stats[3], len(self.channels)),
                ("attachment_count", stats[4], len(self.attachments)),
                ("metadata_count", stats[5], metadata_count),
                ("chunk_count", stats[6], len(self.chunks)),
                ("message_start_time", stats[7], times[0]),
                ("message_end_time", stats[8], times[1]),
            ]
            for field, got, want in checks:
                if got != want:
                    raise Bad("Statistics %s is %d but the file holds %d" % (field, got, want), soff)
            per_channel = stats[9]
            if per_channel:  # an empty map: not available
                for cid in set(per_channel) | set(self.counts):
                    if per_channel.get(cid, -1 if cid in self.counts else 0) != self.counts.get(cid, 0):
                        raise Bad("Statistics channel_message_counts[%d] is %s but the channel has %d messages"
                                  % (cid, per_channel.get(cid, "missing"), self.counts.get(cid, 0)), soff)

        topics = {}
        for cid, (_, topic, _, _) in sorted(self.channels.items()):
            topics[topic] = topics.get(topic, 0) + self.counts.get(cid, 0)
        return {"ok": True, "messages": messages, "chunks": len(self.chunks), "channels": topics,
                "schemas": [self.schemas[s][0] for s in self.schema_order]}


def main():
    parser = argparse.ArgumentParser(
        description="Check an MCAP file (format version 0; chunks uncompressed or zstd, the latter with the "
                    "zstandard module) against the specification: framing, CRCs, indexes, summary offsets and "
                    "statistics.")
    parser.add_argument("file", help="the .mcap file")
    args = parser.parse_args()
    try:
        with open(args.file, "rb") as fh:
            data = memoryview(fh.read())
    except OSError as e:
        print("mcap_check: %s: cannot read: %s at offset 0" % (args.file, e.strerror), file=sys.stderr)
        return 1
    try:
        result = Checker(data).run()
    except Bad as e:
        print("mcap_check: %s: %s at offset %d" % (args.file, e.what, e.offset), file=sys.stderr)
        return 1
    except CannotCheck as e:
        print("mcap_check: %s: cannot check: %s (at offset %d)" % (args.file, e.what, e.offset), file=sys.stderr)
        return 2
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
