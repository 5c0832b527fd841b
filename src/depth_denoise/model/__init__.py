"""The denoising network (paper §Network & Training): UNet, losses, Lightning module and data."""
