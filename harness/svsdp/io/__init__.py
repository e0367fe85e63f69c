"""I/O of the runtime's buses and logs: the DDS types, MCAP logs, the recorder of DDS
topics and CAN frames, the CAN bench and the SLCAN rig (the DDS client is
svsdp.dds_client)."""
