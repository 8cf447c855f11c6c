//! Transient images kept across frames, keyed by what they are (format, size, mips, memory
//! category): a frame that asks for the same images as the last one allocates nothing. The
//! pool is generic over the allocator so that it is tested without a GPU; the Vulkan layer
//! implements [`Allocate`].

use ash::vk;

use super::{Category, CompiledImage};

/// Makes and destroys physical images for the pool.
pub trait Allocate {
    type Image: Clone;
    type Error;
    fn create(
        &mut self,
        image: &CompiledImage,
        usage: vk::ImageUsageFlags,
    ) -> Result<Self::Image, Self::Error>;
    /// Destroys an image the pool no longer keeps. The GPU may still be using it from frames
    /// in flight: the implementation waits for them first.
    fn destroy(&mut self, image: Self::Image, category: Category);
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Key {
    format: vk::Format,
    extent: (u32, u32),
    mips: u32,
    category: Category,
}

struct Entry<I> {
    key: Key,
    usage: vk::ImageUsageFlags,
    image: I,
    /// Frames since this entry was last used.
    idle: u32,
}

/// Entries unused for this many frames are released (images of an effect switched off).
pub const IDLE_FRAMES: u32 = 120;

pub struct Pool<I> {
    entries: Vec<Entry<I>>,
    /// Images created over the pool's life (tests: a steady frame creates none).
    pub created: u64,
}

impl<I: Clone> Default for Pool<I> {
    fn default() -> Self {
        Pool {
            entries: Vec::new(),
            created: 0,
        }
    }
}

impl<I: Clone> Pool<I> {
    /// The physical image of each transient the frame uses (None where it uses none), reusing
    /// entries of earlier frames in order. An entry whose usage lacks a flag the frame needs is
    /// remade with the union (usage only grows). Entries of sizes no longer asked for (a
    /// resize) and entries idle for [`IDLE_FRAMES`] frames are released.
    pub fn acquire<A: Allocate<Image = I>>(
        &mut self,
        needs: &[Option<CompiledImage>],
        alloc: &mut A,
    ) -> Result<Vec<Option<I>>, A::Error> {
        let mut taken = vec![false; self.entries.len()];
        let mut out = Vec::with_capacity(needs.len());
        for need in needs {
            let Some(need) = need else {
                out.push(None);
                continue;
            };
            let key = Key {
                format: need.desc.format,
                extent: need.extent,
                mips: need.desc.mips,
                category: need.desc.category,
            };
            let found = (0..self.entries.len()).find(|&i| !taken[i] && self.entries[i].key == key);
            let index = match found {
                Some(i) if self.entries[i].usage.contains(need.usage) => i,
                Some(i) => {
                    let usage = self.entries[i].usage | need.usage;
                    let image = alloc.create(need, usage)?;
                    self.created += 1;
                    let old = std::mem::replace(&mut self.entries[i].image, image);
                    alloc.destroy(old, key.category);
                    self.entries[i].usage = usage;
                    i
                }
                None => {
                    let image = alloc.create(need, need.usage)?;
                    self.created += 1;
                    self.entries.push(Entry {
                        key,
                        usage: need.usage,
                        image,
                        idle: 0,
                    });
                    taken.push(false);
                    self.entries.len() - 1
                }
            };
            taken[index] = true;
            self.entries[index].idle = 0;
            out.push(Some(self.entries[index].image.clone()));
        }
        let extents: Vec<(u32, u32)> = needs.iter().flatten().map(|n| n.extent).collect();
        let mut i = 0;
        while i < self.entries.len() {
            if !taken[i] {
                self.entries[i].idle += 1;
                let stale = !extents.is_empty() && !extents.contains(&self.entries[i].key.extent);
                if stale || self.entries[i].idle >= IDLE_FRAMES {
                    let e = self.entries.swap_remove(i);
                    taken.swap_remove(i);
                    alloc.destroy(e.image, e.key.category);
                    continue;
                }
            }
            i += 1;
        }
        Ok(out)
    }

    /// Releases every entry.
    pub fn clear<A: Allocate<Image = I>>(&mut self, alloc: &mut A) {
        for e in self.entries.drain(..) {
            alloc.destroy(e.image, e.key.category);
        }
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}
