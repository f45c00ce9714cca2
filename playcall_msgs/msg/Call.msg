# A play call, signed by its operator (docs/fleet.md, "Messages" and "Security model").
# Publish it on /<vehicle>/playcall/call. The vehicle checks mac, the HMAC-SHA256 (hex)
# of the call's canonical JSON under the key of operator_name, exactly as over Zenoh:
# a forged, stale or replayed call is refused and logged.
Origin origin
string fleet
string call_id
string sender          # the sending station's ID
int64 seq              # counts the sender's messages
int64 ts_ms            # the sender's wall clock, ms since the Unix epoch
string nonce
string target_vehicle  # exactly one of target_vehicle and target_team is set
string target_team
bool cancel            # true: cancel the play (play must be "")
string play
string operator_name   # the operator whose key signs the call (`operator` in JSON)
string mac
string extra_json      # further signed fields, as a JSON object ("{}": none)
